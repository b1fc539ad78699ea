"""Combining effects: merge the passes of several effects into one (thesis 5.4).

The package's rooms, in the order combining uses them:

- :mod:`~codegen.combine.conditions`: whether two passes can merge, and the
  reason when not (:func:`can_merge`, :data:`CONDITIONS`);
- :mod:`~codegen.combine.merging`: two passes into one (:func:`merge`) and
  two pass sequences into one, keeping each order (:func:`merge_ranges`);
- :mod:`~codegen.combine.log`: what was tried and decided
  (:class:`MergeLogEntry`, :class:`PriorityDecision`, :func:`format_log`);
- :mod:`~codegen.combine.effects`: whole effects (:func:`combine_effects`,
  :func:`combine_into`): one id per camera, light and scene definition,
  renamed textures, inputs resolved by semantic, lifetimes and screen;
- :mod:`~codegen.combine.chaining` and :mod:`~codegen.combine.retexture`: post
  effects chained in order, and passes pointed at other textures;
- :mod:`~codegen.combine.reach`: what reaches the screen once combined:
  dead passes culled (:func:`cull`), effects that are lost reported
  (:func:`losses`);
- :mod:`~codegen.combine.pass_facts`: what all of them read off a pass.

Everything here is pure: no OpenGL, no GUI, no files, and no argument is
ever changed (the IR is frozen).

Example
-------
>>> from codegen.combine import combine_effects, format_log
>>> from codegen.ir import Effect, Pass
>>> combined, log = combine_effects([Effect("shadow", (Pass("shadow_pass", semantics="pre"), Pass("surface"))),
...                                  Effect("lighting", (Pass("lit"),))])
>>> print(format_log(log))
merged 'surface' (shadow) + 'lit' (lighting)
"""

from codegen.combine.conditions import CONDITIONS, MAX_COLOR_TARGETS, MergeCheck, can_merge
from codegen.combine.effects import Combination, combine_effects, combine_into, finish
from codegen.combine.log import MergeLogEntry, PriorityDecision, format_log
from codegen.combine.merging import merge, merge_ranges
from codegen.combine.reach import Loss, cull, losses, reaching

__all__ = [
    "CONDITIONS",
    "Combination",
    "Loss",
    "MAX_COLOR_TARGETS",
    "MergeCheck",
    "MergeLogEntry",
    "PriorityDecision",
    "can_merge",
    "combine_effects",
    "combine_into",
    "cull",
    "finish",
    "losses",
    "format_log",
    "merge",
    "merge_ranges",
    "reaching",
]
