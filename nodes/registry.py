"""The node-type registry: what node types exist, their pins and parameters.

A node type is a class derived from :class:`NodeType`, registered with
:func:`register`, which refuses duplicates and malformed classes. Types keep
stable names; old names stay loadable through ``aliases``.

No OpenGL, no GUI, no document here: node types describe themselves and
their contributions; the graph layer (``nodegraph``) drives them.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

from nodes.errors import GraphFormatError

# Pin kinds that are not GLSL value types.
STRUCTURAL_PIN_TYPES = ("scene", "camera", "light", "texture", "target", "output", "pass", "function", "varying", "uniform", "any")


@dataclass(frozen=True)
class PinSpec:
    """A pin: ``name``, ``type`` (a GLSL value type or a structural kind),
    whether it takes several links (``multi``) and whether it may stay unlinked."""

    name: str
    type: str
    multi: bool = False
    optional: bool = True
    doc: str = ""

    def __init__(self, name: str, type: str, multi: bool = False, optional: bool = True, doc: str = "") -> None:
        # Written straight into the instance: the generated __init__ of a frozen dataclass sets each
        # field through object.__setattr__, and a compile makes a pin for every parameter of every function.
        d = self.__dict__
        d["name"], d["type"], d["multi"], d["optional"], d["doc"] = name, type, multi, optional, doc


@dataclass(frozen=True)
class ParamSpec:
    """A parameter: its kind for checking and for the editor's widget.

    ``kind`` is one of ``"float"``, ``"int"``, ``"bool"``, ``"str"``,
    ``"enum"`` (``choices``), ``"vec2"``/``"vec3"``/``"vec4"``, ``"color"``
    (rgb), ``"glsl"`` (multi-line code), ``"path"``, ``"size"`` (``[w, h]``,
    ``"viewport"`` or ``{"scale": s}``), ``"list"`` (free JSON list),
    ``"value"`` (a JSON number or list of numbers matching another param's
    GLSL type), ``"dict"``.
    """

    name: str
    kind: str
    default: object = None
    choices: tuple = ()
    minimum: float | None = None
    maximum: float | None = None
    doc: str = ""


class NodeType:
    """Base class of every node type.

    Subclasses set ``type_name``, ``category``, ``params`` and
    ``version``; they override :meth:`inputs` and :meth:`outputs` when pins
    depend on parameters (a ``function`` node has one pin per GLSL parameter).
    """

    type_name: str = ""
    category: str = ""
    # What the node is to the scheduler and the lowering: "pass", "texture",
    # "output", "screen", "value", "scene", "camera", "light" or "macro".
    role: str = ""
    #: A pass type's kind in the IR: "2d" or "3d".
    pass_kind: str = ""
    #: Value pins the renderer sets each frame (a camera's matrices), with their GLSL types;
    #: a ``uniform`` node may take its value from one of them. Never changed.
    frame_value_pins: dict[str, str] = {}
    version: int = 1
    aliases: tuple[str, ...] = ()
    doc: str = ""
    params: tuple[ParamSpec, ...] = ()
    input_pins: tuple[PinSpec, ...] = ()
    output_pins: tuple[PinSpec, ...] = ()

    @classmethod
    def param(cls, name: str) -> ParamSpec | None:
        for p in cls.params:
            if p.name == name:
                return p
        return None

    @classmethod
    def defaults(cls) -> dict:
        return {p.name: _copied(p.default) for p in cls.params}

    @classmethod
    def resolved_params(cls, params: dict) -> dict:
        """Defaults overlaid with the node's own values (a deep copy: changing it changes neither)."""
        out = cls.defaults()
        for key, value in params.items():
            out[key] = _copied(value)
        return out

    @classmethod
    def param_value(cls, params: dict, name: str):
        """One parameter's value, the node's own or the default, *not* copied: read it, never change it.

        Cheaper than :meth:`resolved_params` where pins are computed often.
        """
        if name in params:
            return params[name]
        spec = cls.param(name)
        return spec.default if spec is not None else None

    @classmethod
    def params_view(cls, params: dict) -> dict:
        """Defaults overlaid with the node's own values, *not* copied: read it, never change it.

        What :meth:`resolved_params` gives without its deep copies, for the
        checks, the scheduler and the lowering, which only read (copying every
        parameter of every node costs more than checking them).
        """
        defaults = _DEFAULT_VIEWS.get(cls)
        if defaults is None:
            defaults = _DEFAULT_VIEWS[cls] = {p.name: p.default for p in cls.params}
        return {**defaults, **params}

    @classmethod
    def inputs(cls, params: dict) -> tuple[PinSpec, ...]:
        return cls.input_pins

    @classmethod
    def outputs(cls, params: dict) -> tuple[PinSpec, ...]:
        return cls.output_pins

    @classmethod
    def input_pin(cls, params: dict, name: str) -> PinSpec | None:
        """The input pin called ``name`` for these parameters, or None."""
        for p in cls.inputs(params):
            if p.name == name:
                return p
        return None

    @classmethod
    def output_pin(cls, params: dict, name: str) -> PinSpec | None:
        """The output pin called ``name`` for these parameters, or None."""
        for p in cls.outputs(params):
            if p.name == name:
                return p
        return None

    @classmethod
    def check(cls, params: dict) -> list[str]:
        """Type-specific problems with ``params`` (already resolved), one message each.

        ``params`` may be a :meth:`params_view`: read it, never change it.

        The generic checks against :class:`ParamSpec` are the graph layer's;
        a type overrides this for what only it knows (a valid texture
        format, a value that fits a GLSL type).
        """
        return []

    # ---- hooks: what a node of this type contributes to the generated program ----------------
    # The contexts they are given are described in nodes.hooks; a type overrides the hooks its
    # role needs (missing_hooks says which) and leaves the others alone.

    @classmethod
    def value_expression(cls, node, pin: str, ctx) -> tuple[str, str] | None:
        """Hook: the GLSL expression that output pin ``pin`` of ``node`` stands for, and its type.

        Called by the composer (``nodes.compose``) for every value link it
        follows; ``ctx`` is a :class:`nodes.hooks.ValueContext`, through which
        the hook reads what is linked into its own inputs
        (``ctx.input(node.id, "x", "float")``) and says what the pass must
        declare (``ctx.use_uniform(node.id)``). The type is a GLSL value type,
        or ``"texture"`` for a texture a ``sampler2D`` parameter samples.

        Returns
        -------
        (str, str) or None
            E.g. ``("(sin(time) * 2.0)", "float")``; None when ``pin`` is not
            a value pin of this type (a camera's ``camera`` pin).

        Raises
        ------
        PassgraphError
            The node cannot give a value (a subclass naming the node).
        """
        return None

    @classmethod
    def value_inputs(cls, node, pin: str, ctx) -> tuple[str, ...]:
        """Hook: the input pins of ``node`` whose values :meth:`value_expression` of ``pin`` reads.

        The composer follows them before writing any code, to count how often
        each node is reached (a value used twice goes into a temporary) and to
        find cycles. ``ctx`` is the same :class:`nodes.hooks.ValueContext`;
        ``ctx.uses(node.id)`` already counts this visit.
        """
        return ()

    @classmethod
    def glsl_symbols(cls, node) -> tuple[str, ...]:
        """Hook: the GLSL names ``node`` declares or pastes into code, in any pass.

        Names the generator makes up (implicit uniforms, temporaries) keep
        clear of them (``nodes.compose.graph_symbols``). None by default.
        """
        return ()

    @classmethod
    def lower(cls, node, ctx):
        """Hook: the pass-IR element ``node`` becomes (``codegen.ir``), e.g. a ``TextureSpec``.

        Called once per node by ``nodegraph.lower``, with a
        :class:`nodes.hooks.LoweringContext` for the node's parameters, its
        links, the IR of the nodes it depends on and the errors it raises.
        Textures, cameras, lights and scenes go into the effect's tables;
        functions, uniforms and varyings into the passes that use them.
        """
        raise NotImplementedError(f"node type '{cls.type_name}' defines no lower() hook")

    @classmethod
    def has_hook(cls, name: str) -> bool:
        """Whether this type defines hook ``name`` itself (or a base other than NodeType does)."""
        return getattr(cls, name).__func__ is not getattr(NodeType, name).__func__


#: The hooks each role needs, beyond what every type has (pins, parameters, checks).
REQUIRED_HOOKS: dict[str, tuple[str, ...]] = {
    "value": ("value_expression",),
    "texture": ("value_expression", "lower"),
    "camera": ("lower",),
    "light": ("lower",),
    "scene": ("lower",),
}


def missing_hooks(cls: type[NodeType]) -> tuple[str, ...]:
    """What a type lacks for its role, one phrase each; empty when nothing is missing.

    A type of role ``"value"`` needs a :meth:`NodeType.value_expression`, the
    roles whose nodes become IR elements need :meth:`NodeType.lower`, and a
    pass type a ``pass_kind`` of ``"2d"`` or ``"3d"``.

    Example
    -------
    >>> class Half(NodeType):
    ...     type_name, category, role = "half", "values", "value"
    >>> missing_hooks(Half)
    ('a value_expression() hook (what GLSL its value pins stand for)',)
    """
    found = _MISSING_HOOKS.get(cls)
    if found is None:
        found = [_HOOK_PURPOSE[name] for name in REQUIRED_HOOKS.get(cls.role, ()) if not cls.has_hook(name)]
        if cls.role == "pass" and cls.pass_kind not in ("2d", "3d"):
            found.append(f"a pass_kind of '2d' or '3d' (it has {cls.pass_kind!r})")
        found = _MISSING_HOOKS[cls] = tuple(found)
    return found


_HOOK_PURPOSE = {
    "value_expression": "a value_expression() hook (what GLSL its value pins stand for)",
    "lower": "a lower() hook (what it becomes in the pass IR)",
}
_MISSING_HOOKS: dict[type, tuple[str, ...]] = {}   # class -> what it lacks, worked out once


def _copied(value):
    # Only containers need copying; deepcopy of the scalars that make up most
    # parameters costs more than the rest of a compile of a large graph.
    return copy.deepcopy(value) if isinstance(value, (list, dict, tuple, set)) else value


_TYPES: dict[str, type[NodeType]] = {}
_ALIASES: dict[str, str] = {}
_DEFAULT_VIEWS: dict[type, dict] = {}   # class -> its defaults by name, shared, never changed


def register(cls: type[NodeType]) -> type[NodeType]:
    """Class decorator adding a node type to the registry.

    Raises
    ------
    TypeError
        When the class is not a NodeType, has no name or category, or its
        name (or an alias) is already taken.
    """
    if not (isinstance(cls, type) and issubclass(cls, NodeType)):
        raise TypeError(f"{cls!r} is not a NodeType subclass")
    if not cls.type_name or not cls.category:
        raise TypeError(f"node type {cls.__name__} needs type_name and category")
    for name in (cls.type_name, *cls.aliases):
        if name in _TYPES or name in _ALIASES:
            raise TypeError(f"node type name '{name}' is already registered")
    names = [p.name for p in cls.params]
    if len(names) != len(set(names)):
        raise TypeError(f"node type '{cls.type_name}' declares a parameter twice")
    _TYPES[cls.type_name] = cls
    for alias in cls.aliases:
        _ALIASES[alias] = cls.type_name
    return cls


def get_type(name: str, node: str | None = None) -> type[NodeType]:
    """The node type registered as ``name`` (or an alias of it)."""
    name = _ALIASES.get(name, name)
    try:
        return _TYPES[name]
    except KeyError:
        known = ", ".join(sorted(_TYPES))
        raise GraphFormatError(f"unknown node type '{name}' (known types: {known})", node=node) from None


def all_types() -> dict[str, type[NodeType]]:
    """Every registered type by name, in registration order."""
    return dict(_TYPES)
