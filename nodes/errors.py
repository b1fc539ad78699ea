"""Errors in a graph: its file or document format, parameter values, pin types and cycles.

Raised by the node types (``nodes``) and by the graph layer (``nodegraph``)
that loads, checks, schedules and lowers a graph; each carries diagnostics
naming the offending node. No OpenGL and no GUI here.
"""

from __future__ import annotations

from codegen.diagnostics import PassgraphError


class GraphFormatError(PassgraphError):
    """The graph file or document is malformed (JSON, keys, params, node types, pins)."""


class ParamValueError(GraphFormatError):
    """A parameter's value does not have the shape it needs: a texture size, a GLSL type, a value of a GLSL type.

    Raised where the value is read (``nodes.params.parse_size``,
    ``nodes.glsl_types``), without a node: a caller that knows the node
    either turns the message into a diagnostic of its own or adds the node.
    """


class GraphCycleError(PassgraphError):
    """The pass dependencies contain a cycle; ``cycle`` lists the node ids in order."""

    def __init__(self, message: str, cycle: list[str], diagnostics=None):
        super().__init__(message, diagnostics, node=cycle[0] if cycle else None)
        self.cycle = list(cycle)


class PinTypeError(PassgraphError):
    """A link joins pins whose types do not fit."""
