"""What the editor shows of a finished build, and the Effects stack's problems beside the graph's.

:func:`show_result` puts a preview worker's ``BuildResult`` into the panels:
the Problems tab, the error marks on the canvas, the GLSL tab, the frame
inspector, a line in the log, and the inspector's list of the selected
node's problems. The Problems tab also lists the Effects stack's ``lost``
diagnostics while an effect of the stack is on (:func:`stack_diagnostics`,
set through ``Editor.set_stack_problems``): the frame in the preview is
then missing an effect, which belongs beside the graph's own problems.
Nothing here compiles or renders.
"""

from __future__ import annotations

from codegen.diagnostics import Diagnostic
from nodegraph.editor.problems import owner_node

#: how a problem of the Effects stack starts in the Problems tab
STACK_PREFIX = "effects stack: "


def stack_diagnostics(lines) -> list[Diagnostic]:
    """The Effects stack's ``lost`` lines as diagnostics of no node (errors, as ``passgraph combine`` reports them)."""
    return [Diagnostic(f"{STACK_PREFIX}{line}") for line in lines]


def show_problems(ed) -> None:
    """List the graph's diagnostics and the Effects stack's in the Problems tab."""
    ed.problems.set(list(ed.diagnostics) + list(ed.stack_problems))


def show_result(ed, result) -> None:
    """Show build ``result`` (the latest one asked for) in the editor ``ed``'s panels (see the module notes)."""
    ed.shown_serial = result.serial
    ed.last_result = result
    ed.diagnostics = list(result.diagnostics)
    show_problems(ed)
    errors: dict[str, str] = {}
    for d in ed.diagnostics:
        owner = owner_node(ed.doc, d)
        if d.severity == "error" and owner is not None and owner not in errors:
            errors[owner] = d.message
    ed.canvas.set_errors(errors)
    ed.glsl.set(result.sources, result.log)
    ed.frame_inspector.on_result(result)
    n_err = sum(d.severity == "error" for d in ed.diagnostics)
    if n_err:
        ed.log(f"build {result.serial}: {n_err} error{'s' * (n_err != 1)}", "error")
    else:
        ed.log(f"build {result.serial}: OK, {len(result.sources)} passes in {result.seconds * 1000:.0f} ms", "ok")
    shown = ed.inspector.node_id
    problems = tuple(ed.problems_for(shown)) if shown is not None else ()
    if problems != ed._inspector_problems:
        ed._inspector_problems = problems
        ed._inspector_stale = True  # the inspector lists the node's problems
