"""Per-model parameters against the passes that draw them: a pass's model subset, and model uniforms.

A 3D pass's ``models`` parameter (``{"names": [...], "tags": [...]}``)
selects the models of its scene it draws: those named so or carrying one
of the tags. :func:`selected_models` turns it into model indices and
refuses a name or tag no model of the scene has. :func:`model_uniform_problems`
checks each model's ``uniforms`` against the passes drawing its scene: a
pass must declare the uniform, the value must fit the uniform's type, and
the uniform must not be one a camera or light fills each frame.

Both give plain messages; ``nodegraph.lower`` turns them into diagnostics
naming the node. No OpenGL here.
"""

from __future__ import annotations

from codegen.ir import Pass, SceneSpec
from nodes.errors import ParamValueError
from nodes.glsl_types import flatten


def selected_models(scene: SceneSpec, selection: dict | None,
                    pass_id: str) -> tuple[tuple[int, ...] | None, str | None]:
    """The indices of the models a pass draws (None: all) and the problem with its selection, if any."""
    if selection is None:
        return None, None
    names = list(selection.get("names") or ())
    tags = list(selection.get("tags") or ())
    models = scene.models
    known_names = {m.name for m in models if m.name}
    known_tags = {t for m in models for t in m.tags}
    for what, wanted, known in (("name", names, known_names), ("tag", tags, known_tags)):
        missing = [w for w in wanted if w not in known]
        if missing:
            have = ", ".join(sorted(known)) or "none"
            return None, (f"pass '{pass_id}': models selects {what} '{missing[0]}', which no model of scene "
                          f"'{scene.id}' has (its models' {what}s: {have})")
    chosen = tuple(i for i, m in enumerate(models) if m.name in names or any(t in tags for t in m.tags))
    return chosen, None


def model_uniform_problems(scene_id: str, raw_models: list, passes: list[Pass]) -> list[str]:
    """Problems of the per-model uniform values of a scene, given the lowered passes that draw it.

    ``raw_models`` is the scene's ``models`` parameter as the file has it
    (the values before flattening, so a type's shape can be checked).
    """
    problems = []
    declared: dict[str, list] = {}
    for p in passes:
        for u in p.uniforms:
            declared.setdefault(u.name, []).append((p, u))
    for i, m in enumerate(raw_models):
        for name, value in (m.get("uniforms") or {}).items():
            where = f"scene '{scene_id}': models[{i}].uniforms.{name}"
            users = [(p, u) for p, u in declared.get(name, []) if p.models is None or i in p.models]
            if not users:
                have = ", ".join(sorted(declared)) or "none"
                problems.append(f"{where}: no pass drawing model {i} declares a uniform '{name}' "
                                f"(the passes drawing scene '{scene_id}' declare: {have})")
                continue
            for p, u in users:
                type_name = f"{u.type}[{u.array}]" if u.array else u.type
                if u.source is not None:
                    problems.append(f"{where}: uniform '{name}' of pass '{p.name}' is set each frame from "
                                    f"'{u.source.node}.{u.source.pin}'; a model cannot give it a value")
                    break
                try:
                    flatten(type_name, value)
                except ParamValueError as exc:
                    problems.append(f"{where} does not fit uniform '{name}' ({type_name}) of pass "
                                    f"'{p.name}': {exc.message}")
                    break
    return problems
