"""Output node types: ``output`` (a pass's colour output into a texture) and ``screen``.

An ``output`` node takes a pass (``pass``) and writes one texture
(``target``): either with its own ``code`` (statements ending in the write
of the variable named after the texture) or with the value linked into
``value``, composed into code by ``nodes.compose``. The ``screen`` node
names the texture shown or saved. No OpenGL and no GUI here.
"""

from __future__ import annotations

from nodes.registry import NodeType, ParamSpec, PinSpec, register

BLEND_FACTORS = ("zero", "one", "src_color", "one_minus_src_color", "dst_color", "one_minus_dst_color",
                 "src_alpha", "one_minus_src_alpha", "dst_alpha", "one_minus_dst_alpha")
BLEND_OPS = ("add", "subtract", "reverse_subtract", "min", "max")


@register
class Output(NodeType):
    """A colour output of a pass, written by code or by a linked value."""

    type_name = "output"
    category = "outputs"
    role = "output"
    doc = "Writes a pass's colour into a texture: GLSL statements in 'code', or the value linked into 'value'."
    params = (
        ParamSpec("code", "glsl", "", doc="statements whose last one assigns the target texture's name"),
        ParamSpec("blend", "dict", None, doc="{'src': factor, 'dst': factor, 'op': op}; null: no blending"),
        ParamSpec("color_mask", "list", [True, True, True, True]),
        ParamSpec("priority", "int", 0, doc="the higher one wins when effects combine"),
    )
    input_pins = (
        PinSpec("pass", "output", optional=False, doc="from a pass's outputs"),
        PinSpec("value", "any", doc="a GLSL value; its code is composed here"),
    )
    output_pins = (PinSpec("target", "target", doc="into a texture's write"),)

    @classmethod
    def check(cls, params: dict) -> list[str]:
        problems = []
        code = params.get("code")
        if not isinstance(code, str):
            problems.append(f"code must be a string of GLSL statements, got {code!r}")
        blend = params.get("blend")
        if blend is not None:
            if not isinstance(blend, dict):
                problems.append(f"blend must be an object {{src, dst, op}} or null, got {blend!r}")
            else:
                for key, val in blend.items():
                    if key in ("src", "dst"):
                        if val not in BLEND_FACTORS:
                            problems.append(f"blend.{key} must be one of {', '.join(BLEND_FACTORS)}, got {val!r}")
                    elif key == "op":
                        if val not in BLEND_OPS:
                            problems.append(f"blend.op must be one of {', '.join(BLEND_OPS)}, got {val!r}")
                    else:
                        problems.append(f"blend has unknown key '{key}' (expected src, dst, op)")
        mask = params.get("color_mask")
        if not (isinstance(mask, list) and len(mask) == 4 and all(isinstance(v, bool) for v in mask)):
            problems.append(f"color_mask must be four booleans [r, g, b, a], got {mask!r}")
        pr = params.get("priority")
        if not (isinstance(pr, int) and not isinstance(pr, bool)):
            problems.append(f"priority must be an integer, got {pr!r}")
        return problems


@register
class Screen(NodeType):
    """The texture shown in the window (or saved): the end of the graph."""

    type_name = "screen"
    category = "outputs"
    role = "screen"
    doc = "Shows the linked texture; passes nothing shown depends on are culled."
    input_pins = (PinSpec("image", "texture", optional=False),)
