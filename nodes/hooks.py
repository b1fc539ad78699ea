"""What a node type's hooks are given: the contexts of value composition and of lowering.

A node type owns what it contributes to the generated program through the
hooks of :class:`nodes.registry.NodeType`:

* ``value_expression`` / ``value_inputs``: the GLSL expression one of its
  value pins stands for, and which of its input pins feed that expression
  (called by the composer, ``nodes.compose``, with a :class:`ValueContext`);
* ``glsl_symbols``: the GLSL names its nodes declare or paste into code, so
  that names made up by the generator never meet them;
* ``lower``: the pass-IR element a node becomes (a ``TextureSpec``, a
  ``UniformSpec`` ...), called by ``nodegraph.lower`` with a
  :class:`LoweringContext`.

The contexts are protocols: a hook uses only what they offer, which is what
keeps node types free of the graph layer (``nodes`` never imports
``nodegraph``). Which hooks a role needs is :func:`nodes.registry.missing_hooks`'s
to say.

Only the two protocols and :func:`glsl_name` live here: no code generation,
no document, no OpenGL and no GUI.
"""

from __future__ import annotations

from typing import Protocol


def glsl_name(node) -> str:
    """A node's GLSL identifier: its ``name`` param, or its id.

    Example
    -------
    >>> from types import SimpleNamespace
    >>> glsl_name(SimpleNamespace(id="tint", params={"name": "tint_color"})), glsl_name(SimpleNamespace(id="k", params={}))
    ('tint_color', 'k')
    """
    name = node.params.get("name") if isinstance(node.params, dict) else None
    return name or node.id


class ValueContext(Protocol):
    """What ``value_expression`` and ``value_inputs`` may ask of the composer.

    The composer writes the code of one output (``output_id``): it follows
    the value links from the output's ``value`` pin, asks each node's type
    for its expression, converts between GLSL types and records what the
    pass must declare for the expression to compile.
    """

    #: The output node whose code is being composed.
    output_id: str

    def node(self, node_id: str):
        """The node ``node_id`` (``id``, ``type``, ``params``); GraphFormatError when there is none."""

    def input(self, node_id: str, pin: str, want: str | None) -> str | None:
        """The expression of the value linked into ``node_id.pin``, converted to GLSL type ``want``.

        None when the pin is not linked. Raises PinTypeError when the value
        does not fit ``want`` (the message names both pins).
        """

    def uses(self, node_id: str) -> int:
        """How many times the output's expression reaches ``node_id`` (counted before any code is written)."""

    def temporary_of(self, node_id: str) -> str | None:
        """The temporary already holding ``node_id``'s value in this output's code, or None."""

    def temporary(self, node_id: str, decl_type: str, code: str) -> str:
        """Compute ``code`` once into a new local ``decl_type`` variable for ``node_id``; return its name."""

    def use_function(self, node_id: str) -> None:
        """The pass must declare the GLSL function of ``node_id`` (its ``lower`` gives a FunctionSpec)."""

    def use_uniform(self, node_id: str) -> None:
        """The pass must declare the uniform of ``node_id`` (its ``lower`` gives a UniformSpec)."""

    def use_varying(self, node_id: str) -> None:
        """The pass must declare the varying of ``node_id`` (its ``lower`` gives a VaryingSpec)."""

    def use_texture(self, node_id: str) -> None:
        """The pass samples the texture of ``node_id`` (its ``lower`` gives a TextureSpec)."""

    def implicit_uniform(self, node_id: str, pin: str, glsl_type: str) -> str:
        """The name of a uniform the renderer fills each frame from ``node_id.pin`` (a camera's matrix)."""


class LoweringContext(Protocol):
    """What ``lower`` may ask of the lowering (``nodegraph.lower``)."""

    def node(self, node_id: str):
        """The node ``node_id`` (``id``, ``type``, ``params``)."""

    def params(self, node_id: str) -> dict:
        """The node's parameters over its type's defaults; read them, never change them."""

    def linked(self, node_id: str, pin: str) -> list:
        """The links into ``node_id.pin`` (with ``src``, ``src_pin``, ``src_ref``), in document order."""

    def one_linked(self, node_id: str, pin: str, required: bool = False):
        """The one link into ``node_id.pin``, or None; GraphFormatError for two, or none when ``required``."""

    def lowered(self, node_id: str):
        """The IR element of another node (a light a camera follows), lowered once and entered in the effect."""

    def resolve_path(self, node_id: str, value: str, what: str) -> str:
        """The absolute path of a file the node names, refused when it leaves the graph's folder."""

    def model_source(self, node_id: str, source: str, what: str):
        """A model's source for the IR (a built-in's name or an absolute path) and the
        ``codegen.paths.PathPolicy`` for the files the model names; an unknown built-in is refused."""

    def fail(self, cls, message: str, node: str | None, pin: str | None = None):
        """An exception of class ``cls`` (a PassgraphError) whose diagnostic names the node and its type; raise it."""
