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

from codegen.errors import GraphFormatError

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
