"""The limits of what a graph may ask for, each stated once and checked before the work it bounds.

- ``MAX_NODES``: nodes in one graph document;
- ``MAX_CODE_CHARS``: characters of GLSL code in one parameter (a function's
  ``code``, an output's ``code``, a varying's ``vertex`` or ``fragment``);
- ``MAX_TEXTURE_SIZE``: the side, in pixels, of the viewport (``settings.size``)
  and of every render target once sizes relative to the viewport are resolved;
- the memory budget: the bytes of every render target together
  (:func:`codegen.memory.effect_bytes`), at most ``settings.memory_budget_mb``
  MiB, ``DEFAULT_MEMORY_BUDGET_MB`` when the graph does not say.

``nodegraph.compiler`` checks :func:`document_problems` before anything else
reads the graph and :func:`effect_problems` once the graph is lowered to
passes, so ``passgraph validate`` refuses what ``render`` could not do, with a
message giving the limit. ``MAX_TEXTURE_SIZE`` is what the checks assume with
no OpenGL to ask; the renderer checks every size against its own OpenGL's
limits again before allocating (``renderer.targets.max_texture_size``).
docs/format.md, "Limits", lists them all.

No OpenGL, no GUI and no changes to the document here.
"""

from __future__ import annotations

from codegen.errors import Diagnostic, GraphFormatError
from codegen.ir import Effect, TextureSpec
from codegen.memory import PRIVATE_DEPTH, render_targets, texture_bytes
from nodegraph.document import Document
from nodes import registry

MAX_NODES = 200_000
MAX_CODE_CHARS = 1 << 20            # 1 MiB of ASCII, the only characters GLSL code may hold
# GL_MAX_TEXTURE_SIZE (and renderbuffer and viewport size) of current desktop
# GPUs and of Mesa's software renderers; OpenGL 3.3 itself promises only 1024.
MAX_TEXTURE_SIZE = 16384
DEFAULT_MEMORY_BUDGET_MB = 2048     # 2 GiB
_MIB = 1 << 20


def memory_budget_mb(settings: dict | None) -> int:
    """The graph's memory budget for render targets, in MiB: ``settings["memory_budget_mb"]`` or the default."""
    value = (settings or {}).get("memory_budget_mb")
    return value if isinstance(value, int) and not isinstance(value, bool) and value > 0 else DEFAULT_MEMORY_BUDGET_MB


def document_problems(doc: Document) -> list[Diagnostic]:
    """What in ``doc`` goes beyond a limit: its node count, a GLSL parameter's length, the viewport's size.

    Cheap, and linear in the size of the document: it runs before every other
    check, so a graph past a limit costs no more than reading it.

    Examples
    --------
    >>> doc = Document(settings={"size": [100000, 600], "glsl": "330"})
    >>> [d.message for d in document_problems(doc)]
    ["settings 'size' is [100000, 600]: the viewport is at most 16384 pixels a side"]
    """
    if len(doc.nodes) > MAX_NODES:
        # one message, and nothing more is looked at: the node count bounds all else
        return [Diagnostic(f"the graph has {len(doc.nodes)} nodes; a graph may have at most {MAX_NODES}")]
    found = []
    size = doc.settings.get("size")
    if isinstance(size, (list, tuple)) and any(isinstance(v, int) and v > MAX_TEXTURE_SIZE for v in size):
        found.append(Diagnostic(f"settings 'size' is [{', '.join(str(v) for v in size)}]: the viewport is at most "
                                f"{MAX_TEXTURE_SIZE} pixels a side"))
    code_params: dict[str, tuple[str, ...]] = {}
    for node in doc.nodes.values():
        names = code_params.get(node.type)
        if names is None:
            names = code_params[node.type] = _code_params(node.type)
        for name in names:
            value = node.params.get(name)
            if isinstance(value, str) and len(value) > MAX_CODE_CHARS:
                found.append(Diagnostic(f"parameter '{name}' holds {len(value)} characters of GLSL; code is limited "
                                        f"to {MAX_CODE_CHARS} characters (1 MiB) per parameter",
                                        node=node.id, node_type=node.type))
    return found


def _code_params(type_name: str) -> tuple[str, ...]:
    try:
        cls = registry.get_type(type_name)
    except GraphFormatError:
        return ()   # an unknown type: the graph checks report it
    return tuple(p.name for p in cls.params if p.kind == "glsl")


def effect_problems(effect: Effect, viewport: tuple[int, int] | None = None,
                    settings: dict | None = None) -> list[Diagnostic]:
    """What the render targets of ``effect`` at ``viewport`` would go beyond: the texture size, the memory budget.

    Parameters
    ----------
    effect : Effect
        The lowered graph.
    viewport : (int, int), optional
        The size rendered at; default ``effect.size`` (the graph's ``settings.size``).
    settings : dict, optional
        The graph's settings, for ``memory_budget_mb``.

    Returns
    -------
    list of Diagnostic
        One per texture larger than ``MAX_TEXTURE_SIZE`` a side (on the node
        that made it), then one for the whole graph when the textures together
        need more than the budget, naming the largest of them.
    """
    viewport = tuple(effect.size) if viewport is None else tuple(viewport)
    targets = render_targets(effect, viewport)
    found = []
    at = f"{viewport[0]}x{viewport[1]}"
    for spec, (w, h) in targets:
        if w > MAX_TEXTURE_SIZE or h > MAX_TEXTURE_SIZE:
            found.append(Diagnostic(f"texture '{spec.name}' would be {w}x{h} pixels at viewport {at}; a texture is at "
                                    f"most {MAX_TEXTURE_SIZE} pixels a side", node=spec.origin or None))
    sizes = sorted(((texture_bytes(spec, size), _label(spec)) for spec, size in targets), reverse=True)
    total = sum(b for b, _ in sizes)
    budget = memory_budget_mb(settings)
    if total > budget * _MIB:
        largest = ", ".join(f"{label} {_mib(b)}" for b, label in sizes[:3])
        found.append(Diagnostic(f"the render targets need {_mib(total)} at viewport {at}, more than the memory budget "
                                f"of {budget} MiB (largest: {largest}); lower the sizes or raise settings "
                                f"'memory_budget_mb'"))
    return found


def _label(spec: TextureSpec) -> str:
    if spec.name.startswith(PRIVATE_DEPTH.split("{", 1)[0]):
        return f"the depth buffer of pass '{spec.origin}'"
    return f"'{spec.name}'"


def _mib(n: int) -> str:
    return f"{n / _MIB:.1f} MiB"
