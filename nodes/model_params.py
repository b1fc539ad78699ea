"""Per-model parameters of a scene's ``models`` entries: name, tags, uniforms, material, cull, normals.

A model entry may carry, beside its source and transform:

* ``name`` (a string) and ``tags`` (a list of strings): what a pass's
  ``models`` parameter selects by;
* ``uniforms``: ``{uniform name: value}``; a pass declaring that uniform
  writes the value while it draws this model (its own value otherwise);
* ``material``: fields replacing those of every material of the model
  (``ambient``, ``diffuse``, ``specular``, ``emissive``, ``alpha``,
  ``shininess``, ``shininess_strength``, ``user_flags``, and ``textures``:
  ``{kind: image file}``);
* ``cull``: ``back``, ``front``, ``none`` or ``both``, replacing the pass's
  face culling for this model;
* ``flip_normals``: true turns the model's normals round.

This module checks each entry's own shape (:func:`model_problems`) and
turns it into :class:`codegen.ir.ModelSpec` fields (:func:`model_fields`);
what needs the passes (does a pass declare the uniform, of that type; do
the tags a pass selects exist) is checked when the graph is lowered
(``nodegraph.lower``). No OpenGL here.
"""

from __future__ import annotations

from codegen.names import MATERIAL_TEXTURES
from nodes.glsl_types import float32_problem
from nodes.numbers import is_number

MODEL_PARAM_KEYS = ("name", "tags", "uniforms", "material", "cull", "flip_normals")
MODEL_CULL = ("back", "front", "none", "both")
MATERIAL_COLORS = ("ambient", "diffuse", "specular", "emissive")
MATERIAL_NUMBERS = ("alpha", "shininess", "shininess_strength")
MATERIAL_KEYS = (*MATERIAL_COLORS, *MATERIAL_NUMBERS, "user_flags", "textures")
USER_FLAGS_MAX = (1 << 24) - 1


def _numbers(value) -> bool:
    """A number, or a (nested) list of numbers: what a uniform value can be before its type is known."""
    if isinstance(value, list):
        return bool(value) and all(_numbers(v) for v in value)
    return is_number(value) or isinstance(value, bool)


def model_problems(i: int, m: dict) -> list[str]:
    """What is wrong with the per-model parameters of ``models[i]`` (its own shape only)."""
    where = f"models[{i}]"
    problems = []
    name = m.get("name")
    if name is not None and (not isinstance(name, str) or not name.strip()):
        problems.append(f"{where}.name must be a non-empty string, got {name!r}")
    tags = m.get("tags")
    if tags is not None and (not isinstance(tags, list) or not all(isinstance(t, str) and t.strip() for t in tags)):
        problems.append(f"{where}.tags must be a list of non-empty strings, got {tags!r}")
    uniforms = m.get("uniforms")
    if uniforms is not None:
        if not isinstance(uniforms, dict):
            problems.append(f"{where}.uniforms must be an object {{uniform name: value}}, got {uniforms!r}")
        else:
            for key, value in uniforms.items():
                if not _numbers(value):
                    problems.append(f"{where}.uniforms.{key} must be a number, a boolean or a list of them, "
                                    f"got {value!r}")
                elif float32_problem(value):
                    problems.append(f"{where}.uniforms.{key} {float32_problem(value)}")
    material = m.get("material")
    if material is not None:
        problems.extend(_material_problems(where, material))
    cull = m.get("cull")
    if cull is not None and cull not in MODEL_CULL:
        problems.append(f"{where}.cull must be one of {', '.join(MODEL_CULL)} or null, got {cull!r}")
    flip = m.get("flip_normals")
    if flip is not None and not isinstance(flip, bool):
        problems.append(f"{where}.flip_normals must be true or false, got {flip!r}")
    return problems


def _material_problems(where: str, material) -> list[str]:
    if not isinstance(material, dict):
        return [f"{where}.material must be an object with keys {', '.join(MATERIAL_KEYS)}, got {material!r}"]
    problems = []
    for key, value in material.items():
        at = f"{where}.material.{key}"
        if key in MATERIAL_COLORS:
            if not (isinstance(value, list) and len(value) == 3 and all(is_number(v) for v in value)):
                problems.append(f"{at} must be [r, g, b], got {value!r}")
        elif key in MATERIAL_NUMBERS:
            if not is_number(value):
                problems.append(f"{at} must be a number, got {value!r}")
        elif key == "user_flags":
            if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= USER_FLAGS_MAX:
                problems.append(f"{at} must be an integer from 0 to {USER_FLAGS_MAX} (bits 0-23), got {value!r}")
        elif key == "textures":
            if not isinstance(value, dict):
                problems.append(f"{at} must be an object {{kind: image file}}, got {value!r}")
                continue
            for kind, path in value.items():
                if kind not in MATERIAL_TEXTURES:
                    problems.append(f"{at} has unknown kind '{kind}' (expected {', '.join(MATERIAL_TEXTURES)})")
                elif not isinstance(path, str) or not path.strip():
                    problems.append(f"{at}.{kind} must be an image file path, got {path!r}")
        else:
            problems.append(f"{where}.material has unknown key '{key}' (expected {', '.join(MATERIAL_KEYS)})")
        if key in MATERIAL_COLORS + MATERIAL_NUMBERS and not problems and float32_problem(value):
            problems.append(f"{at} {float32_problem(value)}")
    return problems


def _flat(value) -> tuple:
    if isinstance(value, list):
        return tuple(x for v in value for x in _flat(v))
    return (value,)


def model_fields(node_id: str, i: int, m: dict, ctx) -> dict:
    """The per-model fields of a :class:`codegen.ir.ModelSpec` for ``models[i]`` of scene ``node_id``.

    Image paths of a material's textures are resolved against the graph's
    folder through ``ctx`` (the lowering context), under the graph's path policy.
    """
    fields: dict = {"name": str(m.get("name") or ""), "tags": tuple(m.get("tags") or ()),
                    "cull": m.get("cull"), "flip_normals": bool(m.get("flip_normals", False))}
    # the uniform values keep their JSON shape (nested lists flattened) until a pass's type reads them
    fields["uniforms"] = tuple(sorted((k, _flat(v)) for k, v in (m.get("uniforms") or {}).items()))
    material = []
    for key, value in sorted((m.get("material") or {}).items()):
        if key == "textures":
            value = tuple(sorted((kind, ctx.resolve_path(node_id, path, f"models[{i}].material.textures.{kind}"))
                                 for kind, path in value.items()))
        elif key in MATERIAL_COLORS:
            value = tuple(float(v) for v in value)
        elif key in MATERIAL_NUMBERS:
            value = float(value)
        material.append((key, value))
    fields["material"] = tuple(material)
    return fields

