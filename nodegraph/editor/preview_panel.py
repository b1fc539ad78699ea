"""The preview image in the editor's side panel: the worker's frames in a texture, the camera by mouse.

:class:`PreviewPanel` is the Dear PyGui side of
:class:`~nodegraph.editor.preview.PreviewWorker`: a raw float texture the
worker's newest frame is copied into before each UI frame, the frame time
and the worker's status, the animate checkbox, orbit / zoom / pan by mouse
on the image, and the scene-file picker (View > Preview scene file...). It
never compiles or renders: the worker does, on its own thread.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np


class PreviewPanel:
    """The preview image with its frame time; drag to orbit, wheel to zoom, right-drag to pan."""

    def __init__(self, editor, parent, worker: PreviewWorker | None, width: int | None = None):
        # imported here: the worker above runs (and is tested) without Dear PyGui
        import dearpygui.dearpygui as dpg

        self.dpg = dpg
        self.ed = editor
        self.worker = worker
        w, h = worker.size if worker else (448, 336)
        self.size = (w, h)
        self.buffer = np.zeros(w * h * 4, np.float32)
        self.buffer[3::4] = 1.0
        self.texture = dpg.add_raw_texture(w, h, self.buffer, format=dpg.mvFormat_Float_rgba,
                                           parent=editor.texture_registry)
        show_w = width or w
        with dpg.group(parent=parent):
            # the renderer's read_float gives the top row first, as Dear PyGui wants it
            self.image = dpg.add_image(self.texture, width=show_w, height=int(show_w * h / w))
            with dpg.group(horizontal=True):
                self.status = dpg.add_text("preview: waiting for the first build", color=(150, 154, 166))
            with dpg.group(horizontal=True):
                self.animate = dpg.add_checkbox(label="animate", callback=editor.guard(self._on_animate))
                dpg.add_text("drag: orbit  wheel: zoom  right-drag: pan", color=(120, 124, 136))
            with dpg.group(horizontal=True):
                self.scene_text = dpg.add_text("scene: the graph's", color=(150, 154, 166))
                self.scene_button = dpg.add_button(label="model file...", small=True,
                                                   callback=editor.guard(lambda *a: self.choose_scene()))
                self.scene_clear = dpg.add_button(label="graph's scenes", small=True, show=False,
                                                  callback=editor.guard(lambda *a: self.set_scene(None)))
        self._drag: tuple[int, tuple[float, float]] | None = None
        self._status_text = ""
        self.frames = 0

    # ---- the scene picker -------------------------------------------------------
    def choose_scene(self) -> None:
        """Ask for a model file to show in the preview instead of the graph's scenes (View > Preview scene file...)."""
        self.ed.files.choose_model("Preview scene file", self.set_scene)

    def set_scene(self, path: str | None) -> None:
        """Show the model file ``path`` in the preview as ``passgraph render --scene`` shows it; None: the graph's scenes.

        The model stands on the built-in ground, fitted where the built-in
        objects stand, and the viewer camera is fitted to it
        (:func:`nodegraph.scene_file.show_scene_file`); the graph is not
        changed, so saving it keeps its own models.
        """
        if self.worker is None:
            return
        self.worker.set_scene_file(path)
        name = Path(path).name if path else None
        self.dpg.set_value(self.scene_text, f"scene: {name} (fitted)" if name else "scene: the graph's")
        self.dpg.configure_item(self.scene_clear, show=path is not None)
        self.ed.log(f"preview: showing {path} on the built-in ground" if path else "preview: the graph's own scenes")
        self.ed.schedule_build(0.0)

    def _on_animate(self, sender, app_data, user_data=None) -> None:
        if self.worker:
            self.worker.set_animate(bool(app_data))

    def on_wheel(self, delta: float) -> None:
        """A mouse-wheel step: zoom the preview camera when the mouse is over the image."""
        if self.worker and self.dpg.is_item_hovered(self.image):
            self.worker.camera("zoom", float(delta))

    def take_frame(self) -> bool:
        """Copy a new image from the worker into the texture (before a frame draws it); True if one came."""
        if self.worker is not None and self.worker.take_frame(self.buffer.reshape(self.size[1], self.size[0], 4)):
            self.frames += 1
            return True
        return False

    def on_frame(self) -> None:
        """Per frame: take a new image from the worker, follow mouse drags on the image."""
        dpg = self.dpg
        if self.worker is None:
            return
        self.take_frame()
        # a drag that starts on the image orbits (left) or pans (right) until the button is released
        if self._drag is None:
            for button in (dpg.mvMouseButton_Left, dpg.mvMouseButton_Right):
                if dpg.is_item_hovered(self.image) and dpg.is_mouse_button_down(button):
                    self._drag = (button, tuple(dpg.get_mouse_pos(local=False)))
                    break
        else:
            button, (x0, y0) = self._drag
            x, y = dpg.get_mouse_pos(local=False)
            if (x, y) != (x0, y0):
                self.worker.camera("rotate" if button == dpg.mvMouseButton_Left else "pan", x - x0, y - y0)
                self._drag = (button, (x, y))
            if not dpg.is_mouse_button_down(button):
                self._drag = None
        ms = self.worker.frame_ms
        text = f"preview {self.size[0]}x{self.size[1]}"
        if ms is not None:
            text += f"  frame {ms:.1f} ms"
        if self.worker.status not in ("ok", ""):
            text += f"  ({self.worker.status})"
        if text != self._status_text:
            self._status_text = text
            dpg.set_value(self.status, text)
