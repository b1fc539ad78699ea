"""How the frame inspector shows a captured texture: views, exposure, fitting, the texel under the mouse.

A capture (``renderer.capture.Capture``) holds float texels, top row first.
:func:`display_image` turns it into display RGBA for one view: the colour
(times ``2 ** exposure``, for HDR targets), one channel as grey, or a depth
target's depth, raw or linearised with the camera's near and far planes
and stretched over the range the image holds. :func:`texel_text` reads the
texel under the mouse in the texture's own values.

Plain numpy: no Dear PyGui, no OpenGL.
"""

from __future__ import annotations

import numpy as np

COLOUR_VIEWS = ("colour", "red", "green", "blue", "alpha")
DEPTH_VIEWS = ("depth (linear)", "depth (raw)")
_CHANNEL = {"red": 0, "green": 1, "blue": 2, "alpha": 3}


def views_for(capture) -> tuple[str, ...]:
    """The views that make sense for ``capture``: depth ones for a depth target, colour ones otherwise."""
    return DEPTH_VIEWS if capture.depth else COLOUR_VIEWS


def fit(width: int, height: int, box: int) -> tuple[int, int]:
    """The size of a ``width`` x ``height`` image scaled to fit a ``box`` x ``box`` square, aspect kept."""
    scale = min(box / width, box / height)
    return max(1, round(width * scale)), max(1, round(height * scale))


def sample(data: np.ndarray, width: int, height: int) -> np.ndarray:
    """``data`` (rows, columns, channels) resampled to ``height`` x ``width`` by the nearest texel."""
    rows = ((np.arange(height) + 0.5) * data.shape[0] / height).astype(np.intp)
    cols = ((np.arange(width) + 0.5) * data.shape[1] / width).astype(np.intp)
    return data[rows[:, None], cols[None, :]]


def rgba(data: np.ndarray) -> np.ndarray:
    """Texels of 1 to 4 channels as RGBA: one channel is grey, missing channels 0, a missing alpha 1."""
    h, w, c = data.shape
    out = np.zeros((h, w, 4), np.float32)
    out[..., 3] = 1.0
    if c == 1:
        out[..., :3] = data
    else:
        out[..., :c] = data
    return out


def depth_range(linear: np.ndarray, raw: np.ndarray) -> tuple[float, float] | None:
    """Nearest and farthest distance among the texels something was drawn at (depth below 1), or None."""
    drawn = linear[raw < 1.0]
    if drawn.size == 0:
        return None
    return float(drawn.min()), float(drawn.max())


def display_image(capture, view: str, exposure: float = 0.0, size: tuple[int, int] | None = None) -> np.ndarray:
    """The capture as display RGBA float32 ``(h, w, 4)`` in 0..1 for ``view``.

    Parameters
    ----------
    capture : renderer.capture.Capture
    view : str
        One of :func:`views_for`.
    exposure : float
        Stops: colour is multiplied by ``2 ** exposure`` before it is clamped.
    size : (int, int), optional
        ``(width, height)`` to resample to (nearest texel); default the texture's size.
    """
    data = capture.data
    if size is not None:
        data = sample(data, *size)
    if capture.depth:
        raw = data[..., 0]
        if view == "depth (linear)" and capture.projection is not None:
            from renderer.capture import linear_depth

            lin = linear_depth(raw, capture.projection)
            span = depth_range(lin, raw)
            if span is None:
                grey = np.ones_like(raw)
            else:
                lo, hi = span
                grey = np.where(raw < 1.0, (lin - lo) / max(hi - lo, 1e-12), 1.0)
        else:
            grey = raw
        return rgba(np.clip(grey, 0.0, 1.0)[..., None].astype(np.float32))
    colour = rgba(data)
    if view in _CHANNEL:
        c = _CHANNEL[view]
        grey = colour[..., c] if c < data.shape[2] or c == 3 else np.zeros(colour.shape[:2], np.float32)
        if c < 3:
            grey = grey * 2.0 ** exposure
        out = np.repeat(np.clip(grey, 0.0, 1.0)[..., None], 4, axis=2)
        out[..., 3] = 1.0
        return out.astype(np.float32)
    out = colour.copy()
    out[..., :3] = np.clip(out[..., :3] * 2.0 ** exposure, 0.0, 1.0)
    out[..., 3] = 1.0   # alpha has its own view; shown over nothing it would only darken the colour
    return out


def texel_text(capture, u: float, v: float) -> str:
    """What the texel at ``(u, v)`` (0..1 across and down the image) holds, in words."""
    h, w = capture.data.shape[:2]
    x = min(w - 1, max(0, int(u * w)))
    y = min(h - 1, max(0, int(v * h)))
    texel = capture.data[y, x]
    gl_y = h - 1 - y       # GL counts rows from the bottom
    where = f"texel ({x}, {gl_y}) of {w}x{h}"
    if capture.depth:
        text = f"{where}: depth {texel[0]:.6f}"
        if capture.projection is not None:
            from renderer.capture import linear_depth

            text += f", distance {float(linear_depth(np.array([texel[0]]), capture.projection)[0]):.4g}"
        return text
    values = " ".join(f"{name} {val:.4g}" for name, val in zip("RGBA", texel))
    return f"{where}: {values}"
