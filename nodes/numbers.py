"""What counts as a number in a graph: the one check every layer uses for numbers from a file or an edit.

JSON numbers have no size limit, and Python reads them exactly: ``1e400``
written out as a whole number is an ``int`` that no ``float`` can hold
(``math.isfinite`` and ``float`` raise ``OverflowError`` on it), and ``NaN``,
``Infinity`` and ``1e999`` are floats that no shader, renderer or JSON writer
can use. A graph number is an ``int`` or ``float`` (never a ``bool``) that is
finite and no larger than the largest float. Here nothing raises for any
value, however large.

No OpenGL, no GUI and nothing about node types here.
"""

from __future__ import annotations

import math
import sys

#: The largest magnitude a graph number may have (the largest double, about 1.8e308).
LARGEST = sys.float_info.max

# log10(2): the decimal digits of an integer from its bit length, without
# turning it into text (which Python refuses beyond 4300 digits).
_DIGITS_PER_BIT = math.log10(2)


def is_number(value) -> bool:
    """True for an int or float (not a bool) that is finite and fits a float.

    Example
    -------
    >>> is_number(0.5), is_number(10**400), is_number(float("nan")), is_number(True)
    (True, False, False, False)
    """
    if isinstance(value, bool):
        return False
    if isinstance(value, float):
        return math.isfinite(value)
    if isinstance(value, int):
        return -LARGEST <= value <= LARGEST  # an exact comparison: no conversion that could overflow
    return False


def number_problem(value) -> str | None:
    """Why the number ``value`` cannot be a graph number, or None when it can or is no number at all.

    Example
    -------
    >>> number_problem(float("inf"))
    'is inf (infinite), and a graph holds only finite numbers'
    >>> number_problem(-10**400)
    'is larger than any number a graph can hold (about 1.8e308)'
    """
    if isinstance(value, bool) or not isinstance(value, (int, float)) or is_number(value):
        return None
    if isinstance(value, float):
        what = "not a number" if math.isnan(value) else "infinite"
        return f"is {value!r} ({what}), and a graph holds only finite numbers"
    return "is larger than any number a graph can hold (about 1.8e308)"


def shown_number(value) -> str:
    """A short text of a number for a message; never raises, however large the number.

    Example
    -------
    >>> shown_number(2.5), shown_number(10**400)
    ('2.5', 'a 401-digit number')
    """
    if isinstance(value, int) and not isinstance(value, bool) and not is_number(value):
        return f"a {_digits(value)}-digit number"
    return repr(value)


def _digits(value: int) -> int:
    bits = abs(value).bit_length()
    estimate = int(bits * _DIGITS_PER_BIT) + 1
    # the estimate can be one too many: 10**k has as many bits as numbers just below it
    return estimate - 1 if abs(value) < 10 ** (estimate - 1) else estimate
