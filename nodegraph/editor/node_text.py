"""Messages shown inside a canvas node: wrapped to the node's width, a few lines at most.

An error message written on one line inside a node made the node as wide
as the message, over its neighbours. :func:`message_lines` wraps it at about
the width the node's pins and summary give it and cuts it after a few
lines; the canvas shows the whole text in the message's tooltip (and the
problems panel lists it in full).

Plain text: no Dear PyGui.
"""

from __future__ import annotations

import textwrap

ERROR_CHARS_MIN = 22    # characters a line of a message in a node takes, at least
ERROR_CHARS_MAX = 40    # ... and at most
ERROR_LINES = 3


def message_lines(text: str, chars: int, lines: int = ERROR_LINES) -> str:
    """``text`` wrapped at ``chars`` characters, at most ``lines`` lines, the last cut with an ellipsis.

    Examples
    --------
    >>> print(message_lines("pin 'uv' of node 'blur_h' expects vec2, got vec3 from 'noise.result'", 24))
    pin 'uv' of node
    'blur_h' expects vec2,
    got vec3 from …
    """
    wrapped = textwrap.wrap(" ".join(str(text).split()), chars, break_long_words=True) or [""]
    if len(wrapped) > lines:
        wrapped = wrapped[:lines]
        last = wrapped[-1] + " …"
        wrapped[-1] = last if len(last) <= chars else wrapped[-1][: chars - 2] + " …"
    return "\n".join(wrapped)
