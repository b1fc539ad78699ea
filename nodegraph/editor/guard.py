"""Callbacks that never raise into Dear PyGui.

An exception that escapes a Dear PyGui callback is lost (or ends the frame
loop), so every callback of the editor is wrapped: a ``PassgraphError`` (an
edit the graph refuses) is shown as a refusal with its reason, anything else
as an internal error with where it happened. Callbacks change the document
only through commands, which are atomic, so after a failure the document is
as it was. A view's document slot is wrapped differently: the edit has
already happened when its signal fires, so only the drawing is repaired.

Plain Python: no Dear PyGui here, and nothing is shown by this module itself.
"""

from __future__ import annotations

import functools
import inspect
from collections.abc import Callable

from codegen.errors import PassgraphError


def arity(fn) -> int | None:
    """How many of (sender, app_data, user_data) a callback takes; None when it takes any number."""
    try:
        sig = inspect.signature(fn)
    except (TypeError, ValueError):
        return None
    n = 0
    for p in sig.parameters.values():
        if p.kind == p.VAR_POSITIONAL:
            return None
        if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD):
            n += 1
    return n


def guarded(fn: Callable, refuse: Callable[[str], None], report: Callable[[BaseException], None]) -> Callable:
    """``fn`` as a callback that returns None instead of raising.

    Parameters
    ----------
    fn : callable
        The callback. Dear PyGui passes (sender, app_data, user_data); ``fn``
        is given as many of them as it takes (worked out once, here).
    refuse : callable
        Called with the message of a ``PassgraphError``.
    report : callable
        Called with any other exception.
    """
    n = arity(fn)

    @functools.wraps(fn)
    def wrapper(*args):
        try:
            return fn(*args[:n]) if n is not None else fn(*args)
        except PassgraphError as exc:
            refuse(exc.message)
        except Exception as exc:
            report(exc)
        return None
    return wrapper


def guarded_view(slot: Callable, report: Callable[[BaseException], None], repair: Callable[[], None]) -> Callable:
    """A view's document slot that reports a failure and asks for ``repair`` (a redraw) instead of raising."""
    @functools.wraps(slot)
    def wrapper(*args):
        try:
            return slot(*args)
        except Exception as exc:
            report(exc)
            repair()
        return None
    return wrapper
