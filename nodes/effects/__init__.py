"""Effect nodes (macros) of the catalogue: each module registers one macro type.

Importing this package registers ``downsample``, ``bloom``, ``ssao``,
``tonemap``, ``fxaa`` and ``dof`` (and whatever other effect modules add
themselves here). The macros only describe and expand: no OpenGL, no document and no GUI.
"""

from nodes.effects import downsample, tonemap, bloom, ssao  # noqa: F401
from nodes.effects import fxaa, dof  # noqa: F401
