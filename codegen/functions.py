"""Reading GLSL snippets: a function's signature, and the identifiers a snippet uses.

The node layer gives every ``function`` node's code to :func:`parse_function`
to learn its name, return type and parameters (one input pin per parameter);
the validator and the generator use it to check varyings' ``tout_``/``tin_``
functions, and :func:`identifiers` to find which built-in names a snippet uses
(whole words, comments ignored). :func:`foreign_character` is the one rule for
which characters GLSL code may hold; the graph checks apply it to every piece
of code in a graph.

This is a small scanner, not a GLSL compiler: it understands comments,
qualifiers, arrays and signatures over several lines, and checks that the code
is exactly one function with balanced braces. Every step is linear in the
length of the code (a megabyte of comments or a hundred thousand parameters
reads in a fraction of a second). It never runs a compiler and imports no
OpenGL.
"""

from __future__ import annotations

import re
from collections import Counter

from codegen.code_cache import code_cache
from codegen.diagnostics import CodegenError, Diagnostic
from codegen.ir import FunctionSpec, Param

_PARAM_QUALIFIERS = ("const", "in", "out", "inout")
_PRECISIONS = ("lowp", "mediump", "highp")
_NOT_PARAM_TYPES = frozenset(_PARAM_QUALIFIERS + _PRECISIONS + ("void",))
# words that can start a statement or declaration but never a function's return type
_NOT_TYPES = frozenset(
    "return else case default do if for while switch break continue discard uniform in out inout "
    "const layout struct attribute varying flat smooth centroid invariant precision buffer".split()
)
_WORDS = re.compile(r"[0-9][A-Za-z0-9_]*|\.[ \t\r\n]*[A-Za-z_][A-Za-z0-9_]*|([A-Za-z_][A-Za-z0-9_]*)")
_NO_WORD = frozenset(("",))  # what findall gives for the matches that capture nothing
_ARRAY = r"(?:\s*\[\s*[A-Za-z0-9_]*\s*\])?"
_SIGNATURE = re.compile(
    r"\s*(?P<ret>(?:(?:lowp|mediump|highp|precise)\s+)*[A-Za-z_][A-Za-z0-9_]*" + _ARRAY + r")"
    r"\s+(?P<name>[A-Za-z_][A-Za-z0-9_]*)\s*\("
)
_PARAM = re.compile(
    r"\s*(?P<quals>(?:(?:const|in|out|inout|lowp|mediump|highp|precise)\s+)*)"
    r"(?P<type>[A-Za-z_][A-Za-z0-9_]*)(?P<tarr>" + _ARRAY + r")"
    r"(?:\s+(?P<name>[A-Za-z_][A-Za-z0-9_]*)(?P<narr>" + _ARRAY + r"))?\s*\Z"
)

# The usual shape of a function: a one-word return type and a body with no braces inside it.
# One match reads it whole, where the general reading takes a dozen steps; what it does not
# match (precision, arrays, nested blocks, every mistake) takes the general way, which reads
# the same function from what it does match.
_SIMPLE = re.compile(
    r"\s*(?P<ret>[A-Za-z_][A-Za-z0-9_]*)\s+(?P<name>[A-Za-z_][A-Za-z0-9_]*)\s*"
    r"\((?P<params>[^()]*)\)\s*\{[^{}]*\}\s*\Z"
)
# a parameter list of nothing but 'TYPE NAME' (see _plain_params)
_PLAIN_PARAMS = re.compile(
    r"\s*[A-Za-z_][A-Za-z0-9_]*\s+[A-Za-z_][A-Za-z0-9_]*\s*(?:,\s*[A-Za-z_][A-Za-z0-9_]*\s+[A-Za-z_][A-Za-z0-9_]*\s*)*\Z"
)
_PLAIN_PARAM = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)\s+([A-Za-z_][A-Za-z0-9_]*)")

# a line comment runs to the newline (kept); a block comment to its '*/', or to the end when unclosed
_COMMENT = re.compile(r"//[^\n]*|/\*.*?(?:\*/|\Z)", re.DOTALL)
_NOT_NEWLINE = re.compile(r"[^\n]")
# what GLSL code may hold: printable ASCII, tab, line feed, vertical tab, form feed, carriage return
_FOREIGN = re.compile(r"[^\t\n\v\f\r -~]")


def strip_comments(code: str) -> str:
    """Return ``code`` with every comment replaced by spaces, newlines kept.

    Offsets and line numbers of the result match the input, so a position
    found in the stripped text is a position in the original.

    Examples
    --------
    >>> strip_comments("a; // b\\nc /* d */;")
    'a;     \\nc        ;'
    """
    if "/" not in code:
        return code  # no comment can start: the common case, asked for every snippet
    # One left-to-right scan: each match is the next comment, whichever kind
    # starts first. Looking for each kind separately from every position
    # rescans the rest of the code for the kind that is absent, which made a
    # long run of line comments quadratic.
    return _COMMENT.sub(_blank, code)


def _blank(m: re.Match) -> str:
    text = m.group()
    return _NOT_NEWLINE.sub(" ", text) if "\n" in text else " " * len(text)


@code_cache
def identifiers(code: str) -> frozenset[str]:
    """Every identifier (whole word) that ``code`` uses outside comments.

    Member names after a dot are left out (``material.diffuse`` uses
    ``material``, not ``diffuse``), so a swizzle or field never looks like a
    use of a built-in of the same name.
    """
    # One scan: numbers (with their suffixes: the 'u' of 1u, the 'e5' of 1e5) and
    # members after a dot ('material.diffuse', 'v . x') match as wholes and are
    # dropped; only the third alternative captures a word that is used.
    return frozenset(_WORDS.findall(strip_comments(code))) - _NO_WORD


def foreign_character(code: str) -> tuple[int, str] | None:
    """The first character GLSL code may not hold, as ``(line, message)``, or None.

    GLSL code holds printable ASCII, tabs and line breaks only, in comments as
    well: GLSL 3.30 and 4.10 (and so the default target) define the source
    character set as a subset of ASCII, later versions allow other
    characters only inside comments, and drivers differ in what they do with
    the bytes of one anywhere. One rule for every target keeps a graph that
    passes ``validate`` compiling on every driver.

    Returns
    -------
    (int, str) or None
        The 1-based line of the character in ``code`` and the message naming
        it, its code point and the rule.

    Examples
    --------
    >>> foreign_character("float f() {\\n  return 1.0; // café\\n}")
    (2, "character 'é' (U+00E9) is not allowed in GLSL code: only ASCII, comments included")
    >>> foreign_character("float f() { return 1.0; }") is None
    True
    """
    m = _FOREIGN.search(code)
    if m is None:
        return None
    ch = m.group()
    # A control character or a lone surrogate is shown by its code point only:
    # printed as itself it is invisible or cannot be written to a terminal.
    shown = f"'{ch}' " if ch.isprintable() and not 0xD800 <= ord(ch) <= 0xDFFF else ""
    return (code.count("\n", 0, m.start()) + 1,
            f"character {shown}(U+{ord(ch):04X}) is not allowed in GLSL code: only ASCII, comments included")


def _error(message: str, node: str | None, line: int | None = None) -> CodegenError:
    return CodegenError(message, [Diagnostic(message, node=node, line=line)])


def _line_of(text: str, offset: int) -> int:
    return text.count("\n", 0, offset) + 1


def _excerpt(text: str, offset: int) -> str:
    line = text[offset:].lstrip().split("\n", 1)[0].strip()
    return line if len(line) <= 60 else line[:57] + "..."


_BRACKETS = {("(", ")"): re.compile(r"[()]"), ("{", "}"): re.compile(r"[{}]")}


def _match_close(text: str, start: int, open_ch: str, close_ch: str) -> int:
    """Index of the bracket closing the one at ``start``, or -1."""
    depth = 0
    # only the brackets themselves are visited, not every character of a function's body
    for m in _BRACKETS[(open_ch, close_ch)].finditer(text, start):
        if m.group() == open_ch:
            depth += 1
        else:
            depth -= 1
            if depth == 0:
                return m.start()
    return -1


_SPACES = re.compile(r"\s+")
# a whole word of letters, digits and '_' not starting with a digit (ASCII only, as _PARAM reads)
_PLAIN_WORD = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
# words _PARAM reads as qualifiers before a parameter's type
_QUALIFIER_WORDS = frozenset(_PARAM_QUALIFIERS + _PRECISIONS + ("precise",))
_ARRAY_TAIL = re.compile(r"\[.*")
_BEFORE_OPEN = re.compile(r"\s*\[\s*")
_BEFORE_CLOSE = re.compile(r"\s*\]")


def _normalise_array(text: str | None) -> str:
    return _SPACES.sub("", text) if text else ""


def _plain_params(text: str) -> tuple[Param, ...] | None:
    """The parameters when each is 'TYPE NAME' and no two share a name, or None.

    What :func:`_params_one_by_one` reads from such a list, without a match per
    parameter. None for anything else: a qualifier, an array, an empty list, or a
    type or name that the one-by-one reading refuses, which that reading then names.
    """
    if not _PLAIN_PARAMS.match(text):
        return None
    pairs = _PLAIN_PARAM.findall(text)
    if any(t in _QUALIFIER_WORDS or t in _NOT_PARAM_TYPES for t, _ in pairs):
        return None
    params = tuple([Param(t, n) for t, n in pairs])
    return params if len({p.name for p in params}) == len(params) else None


def _parse_params(text: str, where: str, origin: str, line: int) -> tuple[Param, ...]:
    plain = _plain_params(text)
    return plain if plain is not None else _params_one_by_one(text, where, origin, line)


def _params_one_by_one(text: str, where: str, origin: str, line: int) -> tuple[Param, ...]:
    body = text.strip()
    if body in ("", "void"):
        return ()
    params = []
    append = params.append
    # One regex match per parameter and nothing else that grows with the list:
    # a signature of a hundred thousand parameters reads in linear time.
    for index, chunk in enumerate(body.split(","), start=1):
        words = chunk.split()
        if (len(words) == 2 and words[0] not in _QUALIFIER_WORDS
                and _PLAIN_WORD.match(words[0]) and _PLAIN_WORD.match(words[1])):
            # The common 'TYPE NAME' with no qualifier nor array reads without _PARAM, whose
            # groups and backtracking were most of the cost of reading a signature; _PARAM
            # gives the same Param for it (the first word is not a qualifier, so it is the type).
            if words[0] in _NOT_PARAM_TYPES:
                raise _error(f"{where}: parameter {index} ('{' '.join(words)}') has no type", origin or None, line)
            append(Param(words[0], words[1]))
            continue
        m = _PARAM.match(chunk)
        if m is None:
            raise _error(
                f"{where}: cannot read parameter {index} '{' '.join(chunk.split())}': "
                f"expected '[const] [in|out|inout] TYPE NAME'", origin or None, line)
        quals_text, type_name, tarr, name, narr = m.groups()
        if name is None:
            raise _error(
                f"{where}: parameter {index} ('{' '.join(chunk.split())}') has no name; "
                f"every parameter needs one", origin or None, line)
        if type_name in _NOT_PARAM_TYPES:
            raise _error(
                f"{where}: parameter {index} ('{' '.join(chunk.split())}') has no type", origin or None, line)
        if tarr or narr:
            type_name += _normalise_array(tarr) + _normalise_array(narr)
        if quals_text:
            quals = quals_text.split()
            type_name = " ".join([q for q in quals if q in _PRECISIONS] + [type_name])
            append(Param(type_name, name, " ".join(q for q in quals if q in _PARAM_QUALIFIERS or q == "precise")))
        else:
            append(Param(type_name, name))
    names = [p.name for p in params]
    if len(set(names)) != len(names):
        # counted once, not per parameter: names.count(name) for each one was quadratic
        counts = Counter(names)
        for name in names:
            if counts[name] > 1:
                raise _error(f"{where}: two parameters are named '{name}'", origin or None, line)
    return tuple(params)


def parse_function(code: str, origin: str = "", stage: str = "fragment", priority: int = 0) -> FunctionSpec:
    """Read one whole GLSL function and return it as a :class:`~codegen.ir.FunctionSpec`.

    Parameters
    ----------
    code : str
        The function's source: ``TYPE NAME(PARAMS) { BODY }``, with comments
        anywhere, qualifiers (``const``, ``in``, ``out``, ``inout``,
        precision), arrays (``float w[5]`` or ``float[5] w``) and a signature
        over several lines.
    origin : str
        Id of the node the code belongs to, named in errors.
    stage, priority : str, int
        Copied into the result.

    Returns
    -------
    FunctionSpec
        ``code`` unchanged; parameters with the precision in ``type`` and an
        array size moved onto the type (``float[5]``).

    Raises
    ------
    CodegenError
        When the code is empty, is not a function, is only a prototype, has
        unbalanced braces or holds more than one function. The diagnostic
        names ``origin`` and the line inside ``code``.

    Examples
    --------
    >>> f = parse_function("vec3 tint(in vec3 c, float k) { return c * k; }", "tint_fn")
    >>> f.name, f.return_type, f.prototype
    ('tint', 'vec3', 'vec3 tint(in vec3 c, float k);')
    """
    if "\r" in code:
        code = code.replace("\r\n", "\n")
    if not origin and stage == "fragment" and priority == 0:
        found = _parse_code(code)  # the code's own reading: no second table for the same answer
        return found if found is not None else _parse(code, origin, stage, priority)  # (which raises)
    return _parse_cached(code, origin, stage, priority)


@code_cache
def _parse_cached(code: str, origin: str, stage: str, priority: int) -> FunctionSpec:
    # The checks, the composition and the lowering each ask for the same code with
    # other origins, stages and priorities: the code itself is read once.
    found = _parse_code(code)
    if found is None:
        _parse(code, origin, stage, priority)  # raises, with the node named in the message
    return FunctionSpec(name=found.name, code=code, return_type=found.return_type, params=found.params,
                        stage=stage, priority=priority, origin=origin)


@code_cache
def _parse_code(code: str) -> FunctionSpec | None:
    """The function ``code`` defines, or None when it is not one (:func:`_parse` says why)."""
    try:
        return _parse(code, "", "fragment", 0)
    except CodegenError:
        return None


def _parse(code: str, origin: str, stage: str, priority: int) -> FunctionSpec:
    """Read ``code`` as one function: the usual shape in one match, any other by :func:`_parse_general`."""
    text = strip_comments(code)
    m = _SIMPLE.match(text)
    if m is None or m.group("ret") in _NOT_TYPES:
        return _parse_general(code, text, origin, stage, priority)
    name = m.group("name")
    where = f"function '{name}' of node '{origin}'" if origin else f"function '{name}'"
    params = _parse_params(m.group("params"), where, origin, _line_of(text, m.start("name")))
    return FunctionSpec(name, code, m.group("ret"), params, stage, priority, origin)


def _parse_general(code: str, text: str, origin: str, stage: str, priority: int) -> FunctionSpec:
    """Read ``code`` (``text``: the code with its comments blanked) as one function, or say what is wrong."""
    where = f"function of node '{origin}'" if origin else "function"
    node = origin or None
    if not text.strip():
        raise _error(
            f"{where}: the code is empty; expected one GLSL function such as 'float f() {{ return 1.0; }}'", node)
    first = len(text) - len(text.lstrip())
    if text[first] == "#":
        raise _error(
            f"{where}: the code must be exactly one function; preprocessor line "
            f"'{_excerpt(text, first)}' before it is not allowed", node, _line_of(text, first))
    m = _SIGNATURE.match(text)
    if m is None:
        raise _error(
            f"{where}: expected a GLSL function 'TYPE NAME(PARAMS) {{ ... }}', found '{_excerpt(text, first)}'", node, _line_of(text, first))
    base_type = m.group("ret").split()[-1]
    if "[" in base_type:
        base_type = _ARRAY_TAIL.sub("", base_type)
    if base_type in _NOT_TYPES:
        raise _error(
            f"{where}: expected a GLSL function 'TYPE NAME(PARAMS) {{ ... }}', found the statement "
            f"'{_excerpt(text, first)}'", node, _line_of(text, first))
    name = m.group("name")
    where = f"function '{name}' of node '{origin}'" if origin else f"function '{name}'"
    sig_line = _line_of(text, m.start("name"))
    ret = " ".join(m.group("ret").split())
    if "[" in ret:
        ret = _BEFORE_OPEN.sub("[", _BEFORE_CLOSE.sub("]", ret))
    open_paren = m.end() - 1
    close_paren = _match_close(text, open_paren, "(", ")")
    if close_paren < 0:
        raise _error(f"{where}: the parameter list has no closing ')'", node, sig_line)
    params = _parse_params(text[open_paren + 1:close_paren], where, origin, sig_line)
    rest = close_paren + 1
    while rest < len(text) and text[rest].isspace():
        rest += 1
    if rest >= len(text) or text[rest] != "{":
        found = "';'" if rest < len(text) and text[rest] == ";" else (
            f"'{_excerpt(text, rest)}'" if rest < len(text) else "the end of the code")
        raise _error(
            f"{where}: expected the function body '{{ ... }}' after the parameters, found {found}",
            node, _line_of(text, min(rest, len(text) - 1)))
    close_brace = _match_close(text, rest, "{", "}")
    if close_brace < 0:
        raise _error(
            f"{where}: the body has no closing '}}' (unbalanced braces)", node, _line_of(text, rest))
    tail = close_brace + 1
    extra = text[tail:]
    if extra.strip():
        at = tail + len(extra) - len(extra.lstrip())
        raise _error(
            f"{where}: the code must be exactly one function, but more follows its closing '}}': "
            f"'{_excerpt(text, at)}' (one function per node)", node, _line_of(text, at))
    return FunctionSpec(name=name, code=code, return_type=ret, params=params, stage=stage,
                        priority=priority, origin=origin)


def signature_line(code: str) -> int:
    """1-based line of ``code`` holding the function's name (1 when it cannot be found)."""
    m = _SIGNATURE.match(strip_comments(code.replace("\r\n", "\n")))
    return _line_of(code, m.start("name")) if m else 1
