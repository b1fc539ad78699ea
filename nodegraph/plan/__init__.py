"""The plan of a compiled effect: ``plan.json`` and the geometry files beside it (format 2, docs/plan.md).

A plan says everything an engine needs to run the generated shaders without
passgraph: per pass, in order, its shader files, the OpenGL state to set,
the textures it samples (with their sampler state) and writes (formats and
sizes resolved at the plan's viewport), its uniforms with their values, the
built-in uniforms its shaders declare and how each is computed, its light
and material blocks; the cameras, lights and scenes resolved (camera
parameters and matrices, light values, each scene's models and transforms);
the std140 layouts of the blocks. Each scene a pass draws is also written,
exactly as the renderer uploads it, to a binary file the plan names
(``scene_ID.bin``: vertex arrays, indices, material textures), so even the
built-in models need nothing from passgraph. Paths in the plan are relative
to the plan's folder.

:func:`build_plan` computes it (loading the scenes, without OpenGL); the
command line's ``compile -o`` and ``combine -o`` write it. The values come
from the renderer's own pure-numpy code (:mod:`renderer.camera`,
:mod:`renderer.frame_cameras`, :mod:`renderer.lights`,
:mod:`renderer.scene_export`), so a plan and ``passgraph render`` agree.

The package puts the plan together here from three parts:
:mod:`nodegraph.plan.values` (plain JSON values, sampler state, uniform data,
texture entries), :mod:`nodegraph.plan.scenes` (scenes and their geometry
files, lights, cameras) and :mod:`nodegraph.plan.passes` (one entry per
pass). The parts never import this module; scenes and passes take their
values from :mod:`nodegraph.plan.values` and never import each other.

This package never imports moderngl or any GUI: ``compile`` needs no OpenGL.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

from codegen.ir import Effect
from codegen.targets import DEFAULT_TARGET
from nodegraph.json_text import format_json
from nodegraph.plan.passes import LIGHT_LAYOUT, MATERIAL_LAYOUT, pass_entry
from nodegraph.plan.scenes import Scenes, camera_entries, light_entry, scene_entry, used_cameras
from nodegraph.plan.cubes import cube_faces
from nodegraph.plan.values import data_file, data_texels, sampling, texture_entry, uniform_data
from renderer.lights import LIGHT_SIZE
from renderer.materials import MATERIAL_SIZE

__all__ = ["PLAN_FORMAT", "Plan", "build_plan", "sampling", "uniform_data", "write_plan"]

# doctest.testmod(nodegraph.plan) collects only what this module defines; the examples of the
# package's public value functions live in nodegraph.plan.values, so they are named here.
__test__ = {"sampling": sampling, "uniform_data": uniform_data}

#: The version of the plan's layout, the value of its ``"format"`` key (a plan without one is format 1).
PLAN_FORMAT = 2


@dataclass
class Plan:
    """A compiled effect's plan: the content of ``plan.json`` and the files it names.

    ``files`` maps a file name (beside ``plan.json``) to its bytes: one
    ``scene_ID.bin`` per scene a pass draws, one ``data_NAME.bin`` per data texture.
    """

    data: dict
    files: dict[str, bytes] = field(default_factory=dict)


def build_plan(effect: Effect, sources, culled=(), lifetimes=None, target: str = DEFAULT_TARGET,
               directory=None, combined_from=None, merge_log=None) -> Plan:
    """The plan of a compiled effect: ``plan.json`` (format 2) and the scene files it names.

    Parameters
    ----------
    effect : codegen.ir.Effect
        The compiled effect; its ``size`` is the plan's viewport size.
    sources : list
        One ``PassSource`` per pass (``name``, ``vertex.text``, ``fragment.text``).
    culled : sequence of str
        Passes dropped because nothing shown depends on them (default ``effect.culled``).
    lifetimes : dict, optional
        Texture -> (first writer, last reader) pass indices; defaults to ``effect.lifetimes``.
    target : str
        The GLSL target the shaders were generated for.
    directory : path, optional
        The folder ``plan.json`` goes into: image and model paths are written
        relative to it (default: the current folder).
    combined_from : list of str, optional
        The graph files a combined effect came from (``combine -o``).
    merge_log : list of MergeLogEntry, optional
        What combining decided (``combine -o``).

    Returns
    -------
    Plan
        ``data`` as docs/plan.md describes it; ``files`` the ``scene_ID.bin``
        geometry of every scene a pass draws.

    Raises
    ------
    RenderError
        A model or image file that is missing or cannot be read, an unknown
        built-in model, or a light camera without its light: what would stop
        ``passgraph render`` too.
    """
    directory = Path(directory if directory is not None else Path.cwd()).resolve()
    size = (int(effect.size[0]), int(effect.size[1]))
    files = {s.name: s for s in sources}
    scenes = Scenes()
    drawn = []
    for p in effect.passes:
        if p.kind == "3d" and p.scene is not None:
            name = scenes.name(p.scene)
            if name not in drawn:
                drawn.append(name)
    used = used_cameras(effect)
    ctx = {"size": size, "directory": directory, "images": {}, "scenes": scenes, "effect": effect,
           "camera_ids": set(used)}
    passes = [pass_entry(i, p, files.get(p.name), ctx) for i, p in enumerate(effect.passes)]
    scene_entries, blobs = {}, {}
    for name in drawn:
        spec = scenes.specs[name]
        entry, blob = scene_entry(name, spec, scenes.arrays(spec), directory)
        scene_entries[name] = entry
        blobs[entry["geometry"]] = blob
    for tex in effect.textures.values():
        if tex.data is not None:
            blobs[data_file(tex)] = data_texels(tex).tobytes()
    lifetimes = effect.lifetimes if lifetimes is None else lifetimes
    cameras = camera_entries(effect, used, scenes, size)
    for entry, p in zip(passes, effect.passes):
        entry["cube_faces"] = cube_faces(p, cameras.get(p.camera.id) if p.camera is not None else None)
    data = {
        "format": PLAN_FORMAT,
        "graph": effect.name,
        "glsl": target,
        "size": list(size),
        "screen": effect.screen,
        "order": [p.name for p in effect.passes],
        "passes": passes,
        "culled": list(culled or effect.culled),
        "lifetimes": {k: list(v) for k, v in sorted(lifetimes.items())},
        "textures": {name: texture_entry(t, size, directory, ctx["images"])
                     for name, t in sorted(effect.textures.items())},
        "cameras": cameras,
        "lights": {lid: light_entry(light) for lid, light in effect.lights.items()},
        "scenes": scene_entries,
        "blocks": {
            "LightBlock": {"layout": "std140", "stride": LIGHT_SIZE,
                           "members": [{"name": n, "type": t, "offset": o} for n, t, o in LIGHT_LAYOUT]},
            "MaterialBlock": {"layout": "std140", "size": MATERIAL_SIZE,
                              "members": [{"name": n, "type": t, "offset": o} for n, t, o in MATERIAL_LAYOUT]},
        },
    }
    if combined_from is not None:
        data["combined_from"] = [str(p) for p in combined_from]
    if merge_log is not None:
        data["merge_log"] = [dataclasses.asdict(entry) for entry in merge_log]
    if effect.lost:
        data["lost"] = list(effect.lost)
    return Plan(data, blobs)


def write_plan(directory, plan: Plan) -> list[Path]:
    """Write ``plan.json`` and the files it names into ``directory``; return the paths written.

    Raises
    ------
    OSError
        A file cannot be written.
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    written = []
    for name, blob in plan.files.items():
        path = directory / name
        path.write_bytes(blob)
        written.append(path)
    path = directory / "plan.json"
    path.write_text(format_json(plan.data), encoding="utf-8")
    written.append(path)
    return written
