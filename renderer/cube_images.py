"""Cube faces as arrays: the direction of every texel of a face, and an equirectangular image resampled to faces.

Face ``i`` follows GL's cube map layout (``codegen.cube.FACES``): texel row
``r`` (the ``r``-th row uploaded, the top row of a face image file) and
column ``c`` of an ``n`` x ``n`` face lie at ``s = (2c + 1) / n - 1``,
``t = (2r + 1) / n - 1``, and look along

=====  ================
face   direction
=====  ================
+x     ( 1, -t, -s)
-x     (-1, -t,  s)
+y     ( s,  1,  t)
-y     ( s, -1, -t)
+z     ( s, -t,  1)
-z     (-s, -t, -1)
=====  ================

so six images seen from inside the cube are upright with +y up on the side
faces. An equirectangular image maps longitude across (its centre column
looks along -z, the column a quarter of the way in along -x) and latitude
down (the top row is +y). Pure numpy: no OpenGL here.
"""

from __future__ import annotations

import numpy as np


def face_directions(face: int, n: int) -> np.ndarray:
    """The unit direction of every texel of face ``face`` (0..5) of an ``n`` x ``n`` cube: ``(n, n, 3)``.

    Examples
    --------
    >>> d = face_directions(0, 1)
    >>> d[0, 0].tolist()
    [1.0, 0.0, 0.0]
    """
    k = (2.0 * np.arange(n) + 1.0) / n - 1.0
    t, s = np.meshgrid(k, k, indexing="ij")
    one = np.ones_like(s)
    x, y, z = {0: (one, -t, -s), 1: (-one, -t, s), 2: (s, one, t), 3: (s, -one, -t),
               4: (s, -t, one), 5: (-s, -t, -one)}[face]
    d = np.stack([x, y, z], axis=-1)
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def equirect_coords(d: np.ndarray, width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
    """Continuous pixel coordinates ``(x, y)`` in an equirectangular image of the unit directions ``d``."""
    lon = np.arctan2(d[..., 0], -d[..., 2])                   # 0 along -z, pi/2 along +x
    lat = np.arcsin(np.clip(d[..., 1], -1.0, 1.0))
    x = (0.5 + lon / (2.0 * np.pi)) * width - 0.5
    y = (0.5 - lat / np.pi) * height - 0.5
    return x, y


def equirect_to_faces(image: np.ndarray, n: int) -> list[np.ndarray]:
    """Resample an equirectangular image (``(h, w, c)``, any dtype) into six ``n`` x ``n`` faces, bilinearly.

    Longitude wraps around; latitude clamps at the poles. Each face keeps
    the image's dtype (8-bit values are rounded).
    """
    src = np.asarray(image)
    h, w = src.shape[:2]
    data = src.astype(np.float32).reshape(h, w, -1)
    faces = []
    for face in range(6):
        x, y = equirect_coords(face_directions(face, n), w, h)
        x0 = np.floor(x).astype(np.int64)
        y0 = np.floor(y).astype(np.int64)
        fx, fy = (x - x0)[..., None], (y - y0)[..., None]
        xa, xb = x0 % w, (x0 + 1) % w
        ya, yb = np.clip(y0, 0, h - 1), np.clip(y0 + 1, 0, h - 1)
        top = data[ya, xa] * (1 - fx) + data[ya, xb] * fx
        bottom = data[yb, xa] * (1 - fx) + data[yb, xb] * fx
        out = top * (1 - fy) + bottom * fy
        if src.dtype == np.uint8:
            out = np.clip(np.rint(out), 0, 255).astype(np.uint8)
        faces.append(out.astype(src.dtype, copy=False))
    return faces
