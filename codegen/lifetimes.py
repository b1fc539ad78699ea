"""Texture lifetimes: from the pass that first renders a texture to the last pass that touches it.

One rule for the whole project. Over the passes in the order they run, a
texture's lifetime is ``(first, last)``: the index of the first pass that
writes it, and the index of the last pass that writes or reads it (a read
before the first write does not start it earlier). A texture that must
outlive the passes (the one shown on screen, one kept after the frame) is
named in ``to_end`` and lasts to the last pass. Textures no pass writes
(images, textures only read) have no lifetime. The renderer may let two
textures whose lifetimes do not overlap share memory.

The scheduler computes lifetimes on node ids, for the order it chose
(:func:`lifetimes`); combining effects recomputes them on the IR of the
combined passes (:func:`pass_lifetimes`). Both cost one visit of every
write and read. Pure data: no OpenGL, and nothing here decides which
textures a caller lists.
"""

from __future__ import annotations

from collections.abc import Collection, Iterable, Sequence

from codegen.ir import Pass


def lifetimes(accesses: Iterable[tuple[Iterable[str], Iterable[str]]],
              to_end: Collection[str] = ()) -> dict[str, tuple[int, int]]:
    """The lifetime of every texture the passes write.

    Parameters
    ----------
    accesses : iterable of (iterable of str, iterable of str)
        For each pass in run order: the textures it writes, and those it reads.
    to_end : collection of str
        Textures that last to the last pass whatever reads them (shown, kept).

    Returns
    -------
    dict of str to (int, int)
        Texture -> (index of its first writer, index of its last writer or
        reader, or of the last pass for one in ``to_end``), in the order of
        the first writes.

    Example
    -------
    >>> lifetimes([(["a"], []), (["b"], ["a"]), (["c"], ["b"])], to_end={"c"})
    {'a': (0, 1), 'b': (1, 2), 'c': (2, 2)}
    >>> lifetimes([(["t"], []), (["out"], [])], to_end={"t"})
    {'t': (0, 1), 'out': (1, 1)}
    """
    first: dict[str, int] = {}
    last: dict[str, int] = {}
    count = 0
    for index, (writes, reads) in enumerate(accesses):
        count = index + 1
        for name in writes:
            first.setdefault(name, index)
            last[name] = index
        for name in reads:
            last[name] = index
    end = count - 1
    ends = set(to_end)
    return {name: (start, end if name in ends else max(last[name], start)) for name, start in first.items()}


def pass_lifetimes(passes: Sequence[Pass], to_end: Collection[str] = ()) -> dict[str, tuple[int, int]]:
    """:func:`lifetimes` of the IR's passes, by texture name.

    A pass writes its colour outputs' textures and its depth buffer, and
    reads its input textures.
    """
    return lifetimes(((_written(p), (i.texture.name for i in p.inputs)) for p in passes), to_end)


def _written(p: Pass) -> list[str]:
    names = [o.texture.name for o in p.outputs]
    if p.depth is not None:
        names.append(p.depth.name)
    return names
