"""What the compile path reads from a piece of GLSL, remembered by the code itself.

A function's signature, the words a snippet uses, its layout in a shader:
the checks, the composition, the lowering, the validation and the generator
each ask for them, for every pass that uses the code. Functions decorated
with :func:`code_cache` work each answer out once per code.

The caches are never cut short during a compile. A cache of fixed size
that forgets its oldest entries fails all at once when a graph holds more
code than it has room for: each step asks for every function in turn, so
each entry is forgotten just before the next step wants it, and a graph of
40 000 functions read each function once per step. So a cache grows for as
long as a compile needs, and the compile driver calls
:func:`trim_code_caches` when a compile starts: a cache holding more than
:data:`CODE_CACHE_LIMIT` entries is emptied. An editor recompiling a graph
of ordinary size after each edit keeps finding its code; a huge graph holds
memory until the next compile.

Plain Python: no OpenGL, and nothing here reads GLSL itself.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import lru_cache
from typing import TypeVar

#: Entries a cache may keep from one compile to the next.
CODE_CACHE_LIMIT = 4096

_F = TypeVar("_F", bound=Callable)
_CACHES: list = []


def code_cache(fn: _F) -> _F:
    """Decorate a pure function of GLSL code (and other hashable arguments) to answer each question once.

    The result is :func:`functools.lru_cache` without a size: ``cache_info``,
    ``cache_clear`` and ``__wrapped__`` work as there. The cache is emptied
    by :func:`trim_code_caches` once it holds more than
    :data:`CODE_CACHE_LIMIT` entries.
    """
    cached = lru_cache(maxsize=None)(fn)
    _CACHES.append(cached)
    return cached


def trim_code_caches(limit: int | None = None) -> None:
    """Empty every :func:`code_cache` that holds more than ``limit`` entries (None: :data:`CODE_CACHE_LIMIT`).

    Called between compiles, never during one. A cache over the limit is
    emptied whole (a :func:`functools.lru_cache` cannot drop only its
    oldest entries); the next compile reads its code afresh.
    """
    limit = CODE_CACHE_LIMIT if limit is None else limit
    for cached in _CACHES:
        if cached.cache_info().currsize > limit:
            cached.cache_clear()
