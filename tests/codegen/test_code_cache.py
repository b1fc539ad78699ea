"""The caches of what is read from GLSL code: they keep every answer during a compile and are emptied
between compiles once they hold more than their limit."""

from __future__ import annotations

from codegen import code_cache
from codegen.code_cache import trim_code_caches


def test_a_code_cache_answers_each_code_once_and_is_emptied_above_the_limit():
    calls = []

    @code_cache.code_cache
    def length(code: str) -> int:
        calls.append(code)
        return len(code)

    try:
        for _ in range(2):
            assert [length(f"code {k}") for k in range(50)] == [6] * 10 + [7] * 40
        assert len(calls) == 50  # the second round found all fifty: nothing was dropped meanwhile
        trim_code_caches(limit=50)
        assert length.cache_info().currsize == 50  # not above the limit: kept for the next compile
        trim_code_caches(limit=49)
        assert length.cache_info().currsize == 0
        length("code 0")
        assert len(calls) == 51
    finally:
        code_cache._CACHES.remove(length)  # a cache of this test only: the compile's trim need not see it
