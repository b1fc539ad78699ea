"""The binding table of one pass: which texture unit, block binding and location each name gets.

The generator decides every number a program's interface needs and returns
them with the sources (:attr:`codegen.linemap.PassSource.bindings`), for
every target: a target with explicit layouts writes them into the GLSL
(``layout(binding = N)``, ``layout(set = 0, binding = N)``,
``layout(location = N)``), for the others a renderer applies them by name
after linking (``glUniform1i`` for sampler units, ``glUniformBlockBinding``
for blocks) or before it (``glBindAttribLocation``). The rules that give the
numbers are in docs/generated-glsl.md, "Bindings and locations".

Data only: no OpenGL, no GUI, no text generation.
"""

from __future__ import annotations

from dataclasses import dataclass, field

#: The uniform block that gathers a pass's loose uniforms on targets that allow none outside blocks.
PASS_UNIFORMS = "PassUniforms"


@dataclass(frozen=True)
class Bindings:
    """The numbers a pass's program is bound by, each keyed by the name it has in the GLSL.

    Every mapping lists its names in the order the numbers were given, and
    numbers count from 0 with no gaps, except the attribute locations, which
    are fixed per standard attribute (``position`` 0, ``normal`` 1,
    ``tangent`` 2, ``texcoord`` 3, ``color`` 4) so one vertex layout serves
    every pass. Treat the mappings as read-only.

    Attributes
    ----------
    samplers : dict of str to int
        Sampler uniform -> texture unit (OpenGL) or binding in
        :attr:`descriptor_set` (Vulkan). Input textures first, in the pass's
        order, then the material maps the fragment code reads.
    blocks : dict of str to int
        Uniform block -> binding point (OpenGL) or binding in
        :attr:`descriptor_set` (Vulkan): ``PassUniforms`` (where the target
        gathers loose uniforms), ``LightBlock``, ``MaterialBlock``, those the
        pass has, in that order. On Vulkan, samplers are numbered after them.
    attributes : dict of str to int
        Vertex input -> location (3D passes; empty for 2D ones).
    outputs : dict of str to int
        Fragment output -> location (the colour attachment it writes).
    block_members : dict of str to tuple of str
        For a block the generator assembles (``PassUniforms``): its members
        in declaration order, so a caller can lay out its buffer by the
        std140 rules. Blocks of a fixed layout (``LightBlock``,
        ``MaterialBlock``) are not listed: docs/generated-glsl.md gives theirs.
    descriptor_set : int or None
        The Vulkan descriptor set of every sampler and block; None for
        OpenGL targets, whose units and binding points are separate.

    Examples
    --------
    The bindings of a lit 3D pass sampling ``shadow_map``:

    >>> b = Bindings(samplers={"shadow_map": 0}, blocks={"LightBlock": 0, "MaterialBlock": 1},
    ...              attributes={"position": 0, "normal": 1}, outputs={"color_buffer": 0})
    >>> b.as_dict()["blocks"]
    {'LightBlock': 0, 'MaterialBlock': 1}
    """

    samplers: dict[str, int] = field(default_factory=dict)
    blocks: dict[str, int] = field(default_factory=dict)
    attributes: dict[str, int] = field(default_factory=dict)
    outputs: dict[str, int] = field(default_factory=dict)
    block_members: dict[str, tuple[str, ...]] = field(default_factory=dict)
    descriptor_set: int | None = None

    def __hash__(self) -> int:
        # the mappings are never changed after the generator made them, so hash their items
        return hash((tuple(self.samplers.items()), tuple(self.blocks.items()), tuple(self.attributes.items()),
                     tuple(self.outputs.items()), tuple(self.block_members.items()), self.descriptor_set))

    def as_dict(self) -> dict:
        """The table as JSON data: the five mappings (member tuples as lists) and ``descriptor_set``."""
        return {
            "samplers": dict(self.samplers),
            "blocks": dict(self.blocks),
            "attributes": dict(self.attributes),
            "outputs": dict(self.outputs),
            "block_members": {name: list(members) for name, members in self.block_members.items()},
            "descriptor_set": self.descriptor_set,
        }
