"""The scenes an effect's 3D passes draw: loaded once, kept across rebuilds while their models stay.

:class:`SceneCache` holds one :class:`~renderer.scene.GpuScene` per set of
models and per vertex layout (with or without tangents), so an edit that
leaves a scene's models alone reuses its buffers. A scene needed only on
the CPU (the bounds a directional light's view is fitted to) is loaded
without uploading it.

This module loads and keeps scenes; it never draws them (the passes do,
:mod:`renderer.pass_runtime`). No GUI here.
"""

from __future__ import annotations

import moderngl
import numpy as np

from codegen.errors import RenderError
from codegen.ir import Effect, ModelSpec, Pass, SceneSpec
from renderer.programs import Log
from renderer.scene import GpuScene, Scene, load_scene


def scene_key(spec: SceneSpec) -> tuple:
    """What tells scenes apart: their models (a scene without models shows the default one)."""
    return spec.models or (ModelSpec("builtin:default"),)


class SceneCache:
    """GPU scenes by models and vertex layout, and CPU-only scenes by models.

    Parameters
    ----------
    ctx : moderngl.Context
    base_dir : path, optional
        Folder for relative model paths.
    """

    def __init__(self, ctx, base_dir=None):
        self.ctx = ctx
        self.base_dir = base_dir
        self._gpu: dict[tuple, GpuScene] = {}      # (models, with tangents) -> GpuScene
        self._cpu: dict[tuple, Scene] = {}         # models -> Scene not uploaded (yet)

    def load(self, effect: Effect, log: Log = None) -> dict[tuple, GpuScene]:
        """The GPU scene of every scene a 3D pass of ``effect`` draws, by its models.

        Raises
        ------
        RenderError
            A 3D pass without scene or camera, or a scene whose models cannot be loaded.
        """
        tangents: dict[tuple, bool] = {}
        specs: dict[tuple, SceneSpec] = {}
        for p in effect.passes:
            if p.kind != "3d":
                continue
            if p.scene is None:
                raise RenderError(f"3D pass '{p.name}' has no scene to draw; link a scene node to its scene pin",
                                  node=p.origin or p.name)
            if p.camera is None:
                raise RenderError(f"3D pass '{p.name}' has no camera; link a camera node to its camera pin",
                                  node=p.origin or p.name)
            models = scene_key(p.scene)
            tangents[models] = tangents.get(models, False) or "tangent" in p.attributes
            specs.setdefault(models, p.scene)
        scenes = {}
        for models, with_tangents in tangents.items():
            key = (models, with_tangents)
            if key not in self._gpu:
                spec = specs[models]
                try:
                    cpu = self._cpu.pop(models, None) or load_scene(spec, self.base_dir)
                except RenderError as exc:
                    if log:
                        log(f"loading scene '{spec.id}' ... FAILED")
                    raise RenderError(f"scene node '{spec.id}': {exc.message}", node=spec.id) from None
                self._gpu[key] = GpuScene(self.ctx, cpu, with_tangents)
                if log:
                    log(f"loading scene '{spec.id}' ... OK ({len(cpu.meshes)} meshes, "
                        f"{len(self._gpu[key].groups)} materials)")
            scenes[models] = self._gpu[key]
        return scenes

    @staticmethod
    def of_pass(scenes: dict[tuple, GpuScene], p: Pass) -> GpuScene | None:
        """The scene a pass draws, out of what :meth:`load` returned (None for a 2D pass)."""
        return scenes[scene_key(p.scene)] if p.kind == "3d" else None

    def cpu_scene(self, spec: SceneSpec) -> Scene:
        """A scene on the CPU: the loaded one of a GPU scene of the same models, or loaded now and kept."""
        key = scene_key(spec)
        for (models, _), gpu in self._gpu.items():
            if models == key:
                return gpu.scene
        if key not in self._cpu:
            self._cpu[key] = load_scene(spec, self.base_dir)
        return self._cpu[key]

    def bounds(self, spec: SceneSpec) -> tuple[np.ndarray, np.ndarray]:
        """A scene's bounding box in world space, ``(lo, hi)``."""
        return self.cpu_scene(spec).bounds()

    def forget_program(self, program: moderngl.Program) -> None:
        """Release the vertex arrays every scene made for a program that no pass uses any more."""
        for scene in self._gpu.values():
            scene.forget_program(program)

    def retain(self, scenes: dict[tuple, GpuScene]) -> None:
        """Release every GPU scene that is not among ``scenes`` (what :meth:`load` returned last)."""
        used = {id(s) for s in scenes.values()}
        for key in [k for k, v in self._gpu.items() if id(v) not in used]:
            self._gpu.pop(key).release()

    def release(self) -> None:
        """Release every GPU scene (CPU scenes stay: they hold no GL objects)."""
        for scene in self._gpu.values():
            scene.release()
        self._gpu.clear()
