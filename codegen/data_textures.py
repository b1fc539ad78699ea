"""Texels made from data instead of rendered: seeded noise, an SSAO sample kernel, a ``.npy`` or ``.exr`` file.

A ``data_texture`` node lowers to a :class:`codegen.ir.TextureSpec` whose
``data`` is a :class:`codegen.ir.DataSource`; :func:`texels` turns that
into the array that is uploaded, the same for the renderer and for the
``data_NAME.bin`` file ``plan.json`` names, so both see the same numbers.

The rules the numbers follow (docs/format.md, "Data textures"):

* ``noise``: one value a channel a texel from NumPy's PCG64 generator
  seeded with ``seed``; ``uniform`` lies in [0, 1), ``signed`` in [-1, 1).
  The values are drawn on the format's own grid (multiples of 2^-11 for
  16-bit floats, 2^-24 for 32-bit floats), so storing them loses nothing
  and the texels read back are exactly the ones drawn; for 8-bit formats
  the byte is drawn, 0..255, read as 0..1.
* ``ssao_kernel``: ``samples`` points in the unit hemisphere around +z,
  denser near the centre (scaled by lerp(0.1, 1, (i/N)^2)), one a texel in
  a row N texels wide.
* ``file``: a ``.npy`` array of shape (h, w) or (h, w, c), top row first,
  loaded without pickles, or an OpenEXR ``.exr`` image (through the
  ``openexr`` package, the Academy Software Foundation's own bindings, when
  it is installed).

Rows are returned bottom row first, as OpenGL stores them. NumPy only: no
OpenGL here.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from codegen.ir import TEXTURE_FORMATS

KINDS = ("noise", "ssao_kernel", "file")
DISTRIBUTIONS = ("uniform", "signed")
# the most texels a data texture may hold (16 M: a 4096x4096 texture)
MAX_TEXELS = 4096 * 4096


class DataTextureError(ValueError):
    """A data texture cannot be made (a missing or malformed file, a format that cannot hold the values)."""


def texel_dtype(fmt: str) -> np.dtype:
    """The NumPy type a colour format's texels are uploaded as (``uint8``, ``float16`` or ``float32``)."""
    if fmt.endswith("32f"):
        return np.dtype(np.float32)
    if fmt.endswith("16f"):
        return np.dtype(np.float16)
    return np.dtype(np.uint8)


def noise(size: tuple[int, int], channels: int, seed: int, distribution: str = "uniform",
          dtype=np.float32) -> np.ndarray:
    """Seeded noise texels, shape ``(h, w, channels)``, exact in ``dtype``.

    Examples
    --------
    >>> a = noise((4, 4), 4, seed=7, distribution="signed")
    >>> a.shape, bool(a.min() >= -1.0), bool(a.max() < 1.0)
    ((4, 4, 4), True, True)
    >>> bool((a == noise((4, 4), 4, seed=7, distribution="signed")).all())
    True
    """
    w, h = size
    dtype = np.dtype(dtype)
    rng = np.random.default_rng(seed)
    if dtype == np.uint8:
        if distribution == "signed":
            raise DataTextureError("signed noise needs a float format (r16f ... rgba32f): 8-bit texels are 0..1")
        return rng.integers(0, 256, size=(h, w, channels), dtype=np.uint8)
    steps = 2 ** (11 if dtype == np.float16 else 24)
    # whole numbers k in [0, steps): k / steps is exact in the format and below 1
    unit = rng.integers(0, steps, size=(h, w, channels)).astype(np.float64) / steps
    values = unit if distribution == "uniform" else 2.0 * unit - 1.0
    return values.astype(dtype)


def ssao_kernel(samples: int, seed: int) -> np.ndarray:
    """``samples`` points in the +z unit hemisphere, denser near the origin, shape ``(samples, 3)``.

    Examples
    --------
    >>> k = ssao_kernel(16, seed=1)
    >>> k.shape, bool((k[:, 2] >= 0).all()), bool((np.linalg.norm(k, axis=1) <= 1.0).all())
    ((16, 3), True, True)
    """
    rng = np.random.default_rng(seed)
    out = np.empty((samples, 3), np.float64)
    for i in range(samples):
        v = np.array([rng.random() * 2.0 - 1.0, rng.random() * 2.0 - 1.0, rng.random()])
        length = np.linalg.norm(v)
        v = v / length if length > 1e-6 else np.array([0.0, 0.0, 1.0])
        v *= rng.random()
        t = i / samples
        v *= 0.1 + 0.9 * t * t           # more samples close to the point: near occluders count most
        out[i] = v
    return out.astype(np.float32)


#: the file types a ``file`` data texture reads
FILE_SUFFIXES = (".npy", ".exr")
# OpenEXR channel names in the order they fill a texel's r, g, b, a
_EXR_ORDER = ("R", "G", "B", "A")


def load_exr(path) -> np.ndarray:
    """An OpenEXR image as float32 ``(h, w, c)``, top row first, through the ``openexr`` package.

    The channels are taken as RGBA, RGB, or else R, G, B, A (then Y, then
    whatever single channel the file has) in that order.

    Raises
    ------
    DataTextureError
        ``openexr`` is not installed, or the file is missing or not an
        image OpenEXR reads.
    """
    try:
        import OpenEXR
    except ImportError:
        raise DataTextureError("reading .exr files needs the openexr package (pip install openexr, or "
                               "passgraph's [exr] extra); or save the image as .npy") from None
    path = Path(path)
    if not path.is_file():
        raise DataTextureError(f"file '{path}' does not exist")
    try:
        with OpenEXR.File(str(path)) as f:
            found = {name: np.asarray(ch.pixels) for name, ch in f.channels().items()}
    except Exception as exc:   # the binding raises plain Exception subclasses for every kind of bad file
        raise DataTextureError(f"file '{path.name}' is not an OpenEXR image: {exc}") from None
    for grouped in ("RGBA", "RGB"):
        if grouped in found:
            return found[grouped].astype(np.float32)
    planes = [found[c] for c in _EXR_ORDER if c in found] or [found[c] for c in ("Y",) if c in found]
    if not planes and len(found) == 1:
        planes = list(found.values())
    if not planes:
        raise DataTextureError(f"file '{path.name}' has channels {', '.join(sorted(found))}; expected R, G, B, A "
                               f"or Y")
    return np.stack([np.asarray(plane, np.float32) for plane in planes], axis=-1)


def load_npy(path, channels: int) -> np.ndarray:
    """A ``.npy`` array (or an ``.exr`` image, :func:`load_exr`) as texels ``(h, w, channels)``, top row first, float32.

    Raises
    ------
    DataTextureError
        The file is missing, is not a plain ``.npy`` array of numbers (or an
        OpenEXR image), has the wrong shape or more channels than ``channels``.
    """
    path = Path(path)
    if path.suffix.lower() not in FILE_SUFFIXES:
        raise DataTextureError(f"'{path.name}' is neither a .npy nor an .exr file")
    if path.suffix.lower() == ".exr":
        array = load_exr(path)
    else:
        try:
            array = np.load(path, allow_pickle=False)
        except FileNotFoundError:
            raise DataTextureError(f"file '{path}' does not exist") from None
        except (OSError, ValueError) as exc:
            raise DataTextureError(f"file '{path}' is not a NumPy array: {exc}") from None
    if array.dtype.kind not in "fiub":
        raise DataTextureError(f"file '{path.name}' holds {array.dtype} values; expected numbers")
    if array.ndim == 2:
        array = array[:, :, None]
    if array.ndim != 3 or not 1 <= array.shape[2] <= 4 or array.shape[0] < 1 or array.shape[1] < 1:
        raise DataTextureError(f"file '{path.name}' has shape {tuple(array.shape)}; expected (h, w) or (h, w, c) "
                               f"with c from 1 to 4")
    if array.shape[2] > channels:
        raise DataTextureError(f"file '{path.name}' has {array.shape[2]} channels; the format holds {channels}")
    if array.shape[0] * array.shape[1] > MAX_TEXELS:
        raise DataTextureError(f"file '{path.name}' is {array.shape[1]}x{array.shape[0]}; at most {MAX_TEXELS} "
                               f"texels")
    if array.shape[2] < channels:
        pad = np.zeros(array.shape[:2] + (channels - array.shape[2],), array.dtype)
        array = np.concatenate([array, pad], axis=2)
    return array.astype(np.float32)


def texels(tex) -> np.ndarray:
    """The texels of data texture ``tex`` (a :class:`codegen.ir.TextureSpec` with ``data``), bottom row first.

    Shape ``(h, w, channels)``, dtype :func:`texel_dtype` of its format.

    Raises
    ------
    DataTextureError
        The data cannot be made (see :func:`noise` and :func:`load_npy`).
    """
    src = tex.data
    channels = TEXTURE_FORMATS[tex.format][0]
    dtype = texel_dtype(tex.format)
    if src.kind == "noise":
        array = noise((tex.size.width, tex.size.height), channels, src.seed, src.distribution, dtype)
    elif src.kind == "ssao_kernel":
        if channels < 3:
            raise DataTextureError(f"an SSAO kernel needs three channels (rgb16f, rgb32f, rgba ...), "
                                   f"got format '{tex.format}'")
        k = ssao_kernel(src.samples, src.seed)
        array = np.zeros((1, src.samples, channels), np.float32)
        array[0, :, :3] = k
        array = array.astype(dtype)
    else:
        array = load_npy(src.path, channels)[::-1]
        if dtype == np.uint8:
            array = np.clip(np.rint(array * 255.0), 0, 255)
        array = array.astype(dtype)
    return np.ascontiguousarray(array)

