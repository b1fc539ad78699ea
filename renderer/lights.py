"""Packing of lights into the std140 ``LightBlock`` (docs/generated-glsl.md, "Lights").

Each light is 64 bytes::

    offset  0  vec3  position       12  int   type (0 directional, 1 point, 2 spot)
            16 vec3  direction      28  int   enabled
            32 vec3  intensity      44  float spot_cutoff (cosine of the half angle)
            48 float spot_exponent  52  float constant_attenuation
            56 float linear_attenuation  60 float quadratic_attenuation

Pure numpy and struct: no OpenGL here (the pass uploads the bytes, :mod:`renderer.pass_runtime`).
"""

from __future__ import annotations

import math
import struct

import numpy as np

from codegen.errors import RenderError
from codegen.ir import LightSpec

LIGHT_SIZE = 64
LIGHT_TYPES = {"directional": 0, "point": 1, "spot": 2}
_LIGHT = struct.Struct("<3fi3fi3ff4f")
assert _LIGHT.size == LIGHT_SIZE
FLOAT32_MAX = float(np.finfo(np.float32).max)


def pack_light(light: LightSpec, view: np.ndarray | None = None) -> bytes:
    """The 64 std140 bytes of one light.

    Parameters
    ----------
    light : LightSpec
    view : numpy.ndarray, optional
        A world → view matrix; when given, position and direction are
        transformed into view space (for passes with ``space == "view"``).

    Returns
    -------
    bytes
        Exactly 64 bytes.

    Raises
    ------
    RenderError
        A value of the light that does not fit a 32-bit float (the graph
        checks refuse these first; an effect built by hand may still hold one).

    Examples
    --------
    >>> len(pack_light(LightSpec(id="sun", kind="directional")))
    64
    """
    for field in ("position", "direction", "intensity", "attenuation", "cutoff_deg", "exponent"):
        _check_float32(light, field)
    position = np.asarray(light.position, dtype=np.float64)
    direction = np.asarray(light.direction, dtype=np.float64)
    norm = float(np.linalg.norm(direction))
    direction = direction / norm if norm > 0.0 else np.array([0.0, -1.0, 0.0])
    if view is not None:
        # Far from the origin, a position that fits may leave the range once moved
        # into view space; the GPU would hold infinity for it, so the largest float goes.
        position = np.clip(view @ np.append(position, 1.0), -FLOAT32_MAX, FLOAT32_MAX)[:3]
        direction = view[:3, :3] @ direction
        direction = direction / max(float(np.linalg.norm(direction)), 1e-12)
    cutoff = math.cos(math.radians(min(max(light.cutoff_deg, 0.0), 180.0)))
    return _LIGHT.pack(*position, LIGHT_TYPES[light.kind], *direction, 1 if light.enabled else 0,
                       *light.intensity, cutoff, light.exponent, *light.attenuation)


def _check_float32(light: LightSpec, field: str) -> None:
    value = getattr(light, field)
    for v in value if isinstance(value, (tuple, list)) else (value,):
        # NaN and infinity pack as themselves; a finite value beyond the range makes struct raise
        if abs(v) > FLOAT32_MAX and not (isinstance(v, float) and math.isinf(v)):
            what = "component" if isinstance(value, (tuple, list)) else "value"
            shown = f"{v:g}" if isinstance(v, float) else f"about 1e+{int(math.log10(abs(v)))}"
            raise RenderError(f"light '{light.id}': {field} {what} {shown} does not fit a 32-bit float "
                              f"(max 3.4e38)", node=light.id)


def pack_lights(lights, capacity: int, view: np.ndarray | None = None) -> tuple[bytes, int]:
    """Pack up to ``capacity`` lights into a block of ``capacity * 64`` bytes.

    Slots past the given lights are zero (type 0, ``enabled`` 0).

    Returns
    -------
    (bytes, int)
        The block and the number of lights filled (the ``light_count`` uniform).
    """
    chosen = list(lights)[:capacity]
    data = b"".join(pack_light(light, view) for light in chosen)
    return data + bytes(LIGHT_SIZE * (capacity - len(chosen))), len(chosen)
