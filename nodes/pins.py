"""Which output pin may link to which input pin, and why not.

Pins are typed by a GLSL value type or a structural kind
(``nodes.registry.STRUCTURAL_PIN_TYPES``). The rules:

* structural kinds link to the same kind (``texture -> texture``,
  ``target -> target``, ``pass -> pass`` ...);
* a ``texture`` also feeds a function's ``sampler2D``, ``sampler2DShadow`` or ``samplerCube`` parameter;
* a pass's ``uniforms``/``functions``/``varyings`` pins (kinds ``uniform``,
  ``function``, ``varying``) take the value pin of a node of that type;
* an ``any`` pin (an output's ``value``) takes any GLSL value;
* GLSL values link to the same type, or by the implicit conversions
  ``float -> vecN`` and ``vec3 -> vec4``.

Nodes are passed duck-typed (anything with ``id``, ``type`` and ``params``),
so this module needs no document. No OpenGL and no GUI here.
"""

from __future__ import annotations

from functools import lru_cache

from nodes import glsl_types
from nodes.registry import get_type

NODE_KIND_PINS = ("uniform", "function", "varying")


@lru_cache(maxsize=2048)
def pin_type_problem(src_type_name: str, src_pin_type: str, dst_pin_type: str) -> str | None:
    """Why a pin of type ``src_pin_type`` on a ``src_type_name`` node cannot feed ``dst_pin_type``.

    Returns the reason in the form ``"expects vec2, got vec3"``, or None when
    the link is allowed.
    """
    if dst_pin_type in NODE_KIND_PINS:
        if src_type_name == dst_pin_type:
            return None
        return f"expects a {dst_pin_type} node, got a {src_pin_type} pin of a {src_type_name} node"
    if dst_pin_type == "any":
        if glsl_types.is_value_type(src_pin_type):
            return None
        return f"expects a GLSL value, got {src_pin_type}"
    if dst_pin_type in ("sampler2D", "sampler2DShadow", "samplerCube"):
        if src_pin_type == "texture":
            return None
        return f"expects a texture ({dst_pin_type}), got {src_pin_type}"
    if glsl_types.is_value_type(dst_pin_type):
        if glsl_types.is_value_type(src_pin_type) and glsl_types.conversion(src_pin_type, dst_pin_type):
            return None
        return f"expects {dst_pin_type}, got {src_pin_type}"
    if src_pin_type == dst_pin_type:
        return None
    return f"expects {dst_pin_type}, got {src_pin_type}"


def link_problem(src_node, src_pin: str, dst_node, dst_pin: str) -> str | None:
    """The message for a link that is not allowed, or None for a good one.

    Parameters
    ----------
    src_node, dst_node
        Nodes with ``id``, ``type`` and ``params`` (``nodegraph.document.Node``).
    src_pin, dst_pin : str
        The output pin of ``src_node`` and the input pin of ``dst_node``.

    Returns
    -------
    str or None
        e.g. ``"pin 'uv' of node 'blur_h' expects vec2, got vec3 from 'noise.result'"``.
    """
    src_t = get_type(src_node.type, node=src_node.id)
    dst_t = get_type(dst_node.type, node=dst_node.id)
    sp = src_t.output_pin(src_node.params, src_pin)
    if sp is None:
        names = ", ".join(p.name for p in src_t.outputs(src_node.params)) or "none"
        return f"node '{src_node.id}' ({src_node.type}) has no output pin '{src_pin}' (output pins: {names})"
    dp = dst_t.input_pin(dst_node.params, dst_pin)
    if dp is None:
        names = ", ".join(p.name for p in dst_t.inputs(dst_node.params)) or "none"
        return f"node '{dst_node.id}' ({dst_node.type}) has no input pin '{dst_pin}' (input pins: {names})"
    return pins_problem(src_t.type_name, src_node.id, src_pin, sp.type, dst_node.id, dst_pin, dp.type)


def pins_problem(src_type_name: str, src_id: str, src_pin: str, src_pin_type: str,
                 dst_id: str, dst_pin: str, dst_pin_type: str) -> str | None:
    """:func:`link_problem` for two pins already found (the checks of a whole graph look each node's pins up once).

    Parameters
    ----------
    src_type_name : str
        The registered type of the source node (aliases resolved).
    src_id, src_pin, src_pin_type : str
        The source node, its output pin and that pin's type.
    dst_id, dst_pin, dst_pin_type : str
        The destination node, its input pin and that pin's type.

    Returns
    -------
    str or None
        The message naming both pins, or None when the link is allowed.
    """
    why = pin_type_problem(src_type_name, src_pin_type, dst_pin_type)
    if why is None:
        return None
    return f"pin '{dst_pin}' of node '{dst_id}' {why} from '{src_id}.{src_pin}'"
