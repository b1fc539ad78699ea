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

from codegen.ir import LightSpec

LIGHT_SIZE = 64
LIGHT_TYPES = {"directional": 0, "point": 1, "spot": 2}
_LIGHT = struct.Struct("<3fi3fi3ff4f")
assert _LIGHT.size == LIGHT_SIZE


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

    Examples
    --------
    >>> len(pack_light(LightSpec(id="sun", kind="directional")))
    64
    """
    position = np.asarray(light.position, dtype=np.float64)
    direction = np.asarray(light.direction, dtype=np.float64)
    norm = float(np.linalg.norm(direction))
    direction = direction / norm if norm > 0.0 else np.array([0.0, -1.0, 0.0])
    if view is not None:
        position = (view @ np.append(position, 1.0))[:3]
        direction = view[:3, :3] @ direction
        direction = direction / max(float(np.linalg.norm(direction)), 1e-12)
    cutoff = math.cos(math.radians(min(max(light.cutoff_deg, 0.0), 180.0)))
    return _LIGHT.pack(*position, LIGHT_TYPES[light.kind], *direction, 1 if light.enabled else 0,
                       *light.intensity, cutoff, light.exponent, *light.attenuation)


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
