"""Frame capture: what a texture holds right after a given pass, and the frame's per-pass times.

A frame inspector steps through a frame pass by pass. With aliasing
(``renderer.targets``) a later pass may reuse the memory of a texture whose
last reader has run, and a texture several passes write holds only the last
one's result at the end of the frame. So :func:`capture` draws passes
``0..k`` only (``EffectRenderer.frame(last=k)``) and reads the textures
back then: they hold exactly what pass ``k`` left, whatever comes later.
Nothing here runs in a normal frame; a capture costs a partial frame and
a readback, and only when asked for.

:func:`linear_depth` turns a depth texture's 0..1 values into distances
from the camera, using the projection matrix the pass drew with.
:func:`profile_frame` draws one frame with per-pass timing on
(``renderer.timing``), leaving the renderer's normal frames untimed.

No GUI here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from codegen.ir import Effect
from renderer.timing import PassTimer, PassTiming


@dataclass(frozen=True)
class Capture:
    """One texture as it was right after pass ``pass_index``.

    ``data`` is float32 ``(height, width, channels)``, top row first (depth:
    one channel in 0..1; 8-bit formats in 0..1). ``projection`` is the
    matrix of the camera of the pass that wrote a depth texture (None for
    colour or a 2D pass), for :func:`linear_depth`.
    """

    pass_index: int
    pass_name: str
    texture: str
    format: str
    depth: bool
    data: np.ndarray
    projection: np.ndarray | None = None

    @property
    def hdr(self) -> bool:
        """Whether the texture holds floats that may go beyond 0..1 (a float colour format)."""
        return not self.depth and self.format.endswith(("16f", "32f"))


def written_by(effect: Effect, index: int) -> list[str]:
    """Names of the textures pass ``index`` writes: its colour targets, then its depth target."""
    p = effect.passes[index]
    names = [o.texture.name for o in p.outputs]
    if p.depth is not None:
        names.append(p.depth.name)
    return list(dict.fromkeys(names))


def writers(effect: Effect, texture: str) -> list[int]:
    """Indices of the passes that write ``texture``, in frame order."""
    return [i for i in range(len(effect.passes)) if texture in written_by(effect, i)]


def capture(renderer, index: int, textures: list[str] | None = None, time: float | None = None) -> list[Capture]:
    """Draw passes ``0..index`` and read back what they left in ``textures``.

    Parameters
    ----------
    renderer : EffectRenderer
        A built renderer; its context must be current.
    index : int
        The pass after which to look.
    textures : list of str, optional
        The textures to read (default: the ones pass ``index`` writes).
    time : float, optional
        The ``time`` uniform for the partial frame.

    Returns
    -------
    list of Capture
        One per texture, in the order asked.
    """
    effect = renderer.effect
    if not 0 <= index < len(effect.passes):
        raise IndexError(f"pass {index} is not a pass of effect '{effect.name}' ({len(effect.passes)} passes)")
    names = written_by(effect, index) if textures is None else list(textures)
    renderer.frame(time, last=index)
    p = effect.passes[index]
    out = []
    for name in names:
        spec = effect.textures[name]
        depth = spec.kind != "color"
        projection = renderer.pass_projection(index) if depth else None
        out.append(Capture(index, p.name, name, spec.format, depth, renderer.read_float(name), projection))
    return out


def linear_depth(depth: np.ndarray, projection: np.ndarray) -> np.ndarray:
    """Distance along the view axis for window depths ``depth`` (0..1) drawn with ``projection``.

    The inverse of the projection's depth mapping: with ``A = P[2][2]`` and
    ``B = P[2][3]`` and ``z = 2 * depth - 1``, a perspective projection gives
    ``B / (z + A)``, which is ``2 n f / (f + n - z (f - n))``, and an
    orthographic one ``(B - z) / A``, which is ``n + depth (f - n)``.

    Examples
    --------
    >>> from renderer.camera import perspective
    >>> p = perspective(60.0, 1.0, 1.0, 31.0)
    >>> [round(float(v), 4) for v in linear_depth(np.array([0.0, 1.0]), p)]
    [1.0, 31.0]
    """
    m = np.asarray(projection, dtype=np.float64)
    a, b = m[2, 2], m[2, 3]
    z = 2.0 * np.asarray(depth, dtype=np.float64) - 1.0
    if m[3, 2] != 0.0:      # perspective: clip w = -z_view
        return (b / (z + a)).astype(np.float32)
    return ((b - z) / a).astype(np.float32)


def projection_range(projection: np.ndarray) -> tuple[float, float]:
    """``(near, far)`` of a perspective or orthographic projection matrix."""
    m = np.asarray(projection, dtype=np.float64)
    return tuple(float(v) for v in linear_depth(np.array([0.0, 1.0]), m))


def profile_frame(renderer, time: float | None = None) -> list[PassTiming]:
    """Draw one full frame with every pass timed (GPU timer queries; see ``renderer.timing``).

    The renderer's own timer is put back afterwards, so its normal frames
    stay untimed (a timed pass waits for the GL before and after it).
    """
    own = renderer.timer
    timer = PassTimer(renderer.ctx, True)
    renderer.timer = timer
    try:
        renderer.frame(time)
    finally:
        renderer.timer = own
        timer.release()
    return renderer.timings
