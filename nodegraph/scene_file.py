"""``passgraph render --scene FILE``: one model file shown on the built-in ground instead of the graph's scenes.

The graph's own models are dropped before it is compiled, and the compiled
effect's scenes then show the named file, measured and placed where the
built-in objects stand. The model is read with trimesh only; this module
must never import moderngl or the GUI.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from codegen.ir import Effect, ModelSpec
from codegen.paths import BUILTIN_PREFIX, PathPolicy
from nodegraph.document import Document


def drop_models(doc: Document, scene_file: str) -> None:
    """Empty the models of every scene node (on this copy only): ``--scene`` puts ``scene_file`` there."""
    if not Path(scene_file).is_file():
        raise FileNotFoundError(2, "no such file", scene_file)
    for node in doc.nodes.values():
        if node.type == "scene":
            node.params["models"] = []


def show_scene_file(effect: Effect, scene_file: str, allow_outside: bool, scale: float | None,
                    aspect: float | None = None) -> Effect:
    """``effect`` with every scene showing ``scene_file`` on the built-in scene's ground, framed by its viewer cameras.

    Each scene becomes the ground of ``builtin:default`` with the model
    standing where the built-in objects stood (:func:`renderer.fitting.fit_placement`):
    base on the ground, centred over their box, and ``scale`` times its own
    size, or (``scale`` None) as large as fits inside their box. Every viewer
    camera then looks at the placed model from the direction it looked from,
    near enough for the model to fill a good part of the frame
    (:func:`renderer.fitting.fit_viewer`), with the ground around it in
    view; static cameras and the lights stay as the graph has them (they
    aim at the place the model stands on), and light cameras follow their
    lights, so the shadow falls on the ground. The model is read here (no
    OpenGL) to measure it.

    ``aspect`` is the width over height of the frame it is drawn in
    (``effect.size``'s by default).

    The user named this one file on the command line, so it may lie outside
    the graph's folder; the files it names may lie in its own folder (or
    anywhere, when the graph allows outside paths). The graph's own paths
    keep the graph's policy.

    Raises
    ------
    RenderError
        The model cannot be read, has no vertices, or cannot be scaled.
    """
    from renderer.errors import RenderError
    from renderer.fitting import builtin_stage, fit_placement, fit_viewer, meshes_bounds  # trimesh: only --scene

    from renderer.model_files import load_model_file

    path = Path(scene_file).resolve()
    paths = PathPolicy(None if allow_outside else str(path.parent), where="the folder of the --scene model",
                       remedy="keep the files it names in that folder")
    stage = builtin_stage()
    try:
        lo, hi = meshes_bounds(load_model_file(str(path), paths))
        placed = fit_placement(lo, hi, stage, scale)
    except RenderError as exc:
        # said as the renderer says a scene's failed model: on the (first) scene node showing it
        scene = next(iter(effect.scenes), None)
        if scene is None:
            raise
        raise RenderError(f"scene node '{scene}': {exc.message}", node=scene) from None
    model = ModelSpec(str(path), translate=placed.translate, scale=(placed.scale,) * 3, paths=paths)
    # builtin:plane is the unit XZ square at y = 0: stretched to the built-in ground's size and height
    size = stage.ground_hi - stage.ground_lo
    middle = (stage.ground_lo + stage.ground_hi) / 2.0
    ground = ModelSpec(f"{BUILTIN_PREFIX}plane", translate=(float(middle[0]), stage.ground_height, float(middle[2])),
                       scale=(float(size[0]), 1.0, float(size[2])))
    models = (ground, model)
    scenes = {sid: dataclasses.replace(scene, models=models) for sid, scene in effect.scenes.items()}
    if aspect is None:
        aspect = effect.size[0] / effect.size[1]
    placed_lo = lo * placed.scale + np.asarray(placed.translate)
    placed_hi = hi * placed.scale + np.asarray(placed.translate)

    def framed(camera):
        if camera is None or camera.mode != "viewer":
            return camera
        return fit_viewer(camera, placed_lo, placed_hi, aspect)

    cameras = {cid: framed(camera) for cid, camera in effect.cameras.items()}
    passes = tuple(dataclasses.replace(
        p, scene=p.scene if p.scene is None else scenes.get(p.scene.id) or dataclasses.replace(p.scene, models=models),
        camera=cameras.get(p.camera.id) or framed(p.camera) if p.camera is not None else None)
        for p in effect.passes)
    return dataclasses.replace(effect, scenes=scenes, passes=passes, cameras=cameras)
