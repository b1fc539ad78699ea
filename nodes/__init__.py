"""The node-type library: every node type's pins, parameters and checks.

Importing ``nodes`` registers all types (``nodes.registry.all_types()``).
Depends on ``codegen`` only: never on ``nodegraph``, OpenGL or a GUI.
"""

from nodes import registry  # noqa: F401  (the registry first: the type modules register into it)
from nodes import passes, textures, data_textures, values, scene, outputs, macros  # noqa: F401
from nodes import effects, repeat, cube  # noqa: F401  (the effect macros of the catalogue, the repeat macro, cubes)

from nodes.registry import NodeType, ParamSpec, PinSpec, all_types, get_type, register  # noqa: F401
