"""GPU memory of an effect's render targets, known from the pass IR alone.

Which textures the renderer allocates for an effect at a viewport (the
rendered textures its passes touch, and a private depth buffer for each 3D
pass that tests depth without a depth target), how many bytes each takes
(every mip level, every sample, and the single-sampled copy a multisampled
texture is resolved into), and their sum. The renderer allocates exactly
these; ``passgraph validate`` weighs them against the graph's memory budget
before any OpenGL exists. Aliasing (two textures sharing one GPU texture) is
the renderer's and is not counted: the sum is what the textures take without
it, an upper bound.

No OpenGL here, and nothing is allocated.

Example
-------
>>> from codegen.ir import Effect, OutputSpec, Pass, TextureSpec
>>> color = TextureSpec("color", format="rgba16f")
>>> effect_bytes(Effect("e", passes=(Pass("p", kind="2d", outputs=(OutputSpec(color, ""),)),)), (800, 600))
3840000
"""

from __future__ import annotations

from codegen.ir import Effect, Pass, TextureSpec

PRIVATE_DEPTH = "__depth_{index}"


def mip_levels(size: tuple[int, int], mipmaps: bool) -> list[tuple[int, int]]:
    """The size of each level of a texture: only ``size`` without mipmaps, else halving down to 1x1."""
    w, h = size
    levels = [(w, h)]
    while mipmaps and (w > 1 or h > 1):
        w, h = max(1, w // 2), max(1, h // 2)
        levels.append((w, h))
    return levels


def texture_bytes(spec: TextureSpec, size: tuple[int, int]) -> int:
    """GPU bytes of a rendered texture at ``size``: all mip levels, every sample, and its resolve copy.

    Examples
    --------
    >>> texture_bytes(TextureSpec("t", format="rgba8"), (4, 4))
    64
    >>> texture_bytes(TextureSpec("t", format="rgba8", samples=4), (4, 4))
    320
    """
    texels = sum(w * h for w, h in mip_levels(size, spec.mipmaps))
    if spec.is_cube:
        # six faces with their mip levels, and the 2D face each face is drawn in before it is copied
        return 6 * texels * spec.bytes_per_texel + size[0] * size[1] * spec.bytes_per_texel
    main = texels * spec.bytes_per_texel * max(1, spec.samples)
    resolve = texels * spec.bytes_per_texel if spec.samples else 0
    return main + resolve


def pass_needs_private_depth(p: Pass) -> bool:
    """A 3D pass that tests or writes depth but has no depth target gets one of its own."""
    return p.kind == "3d" and p.depth is None and (p.state.depth_test or p.state.depth_write)


def private_depth_spec(p: Pass, index: int) -> TextureSpec:
    """The private depth buffer of pass ``index``: depth24 (with stencil when the pass uses it)."""
    # It must match the colour targets' sample count or the framebuffer is incomplete.
    samples = max((o.texture.samples for o in p.outputs), default=p.state.samples)
    fmt = "depth24_stencil8" if p.state.stencil is not None else "depth24"
    return TextureSpec(name=PRIVATE_DEPTH.format(index=index), kind="depth_stencil" if p.state.stencil else "depth",
                       format=fmt, size=p.viewport, samples=samples, filter="nearest", origin=p.origin or p.name)


def render_targets(effect: Effect, viewport: tuple[int, int]) -> list[tuple[TextureSpec, tuple[int, int]]]:
    """Every texture the renderer allocates for ``effect`` at ``viewport``, with its size in pixels.

    The rendered textures the passes write or read (in the order the passes
    first touch them; ``effect.textures`` gives each name's spec), then the
    private depth buffers. Image textures are left out: their size is the
    image file's.
    """
    specs: dict[str, TextureSpec] = {}
    for p in effect.passes:
        touched = [o.texture for o in p.outputs] + ([p.depth] if p.depth is not None else [])
        touched += [i.texture for i in p.inputs]
        for spec in touched:
            if spec.name not in specs:
                specs[spec.name] = effect.textures.get(spec.name, spec)
    found = [(spec, spec.size.resolve(viewport)) for spec in specs.values() if not spec.loaded]
    for index, p in enumerate(effect.passes):
        if pass_needs_private_depth(p):
            spec = private_depth_spec(p, index)
            found.append((spec, spec.size.resolve(viewport)))
    return found


def effect_bytes(effect: Effect, viewport: tuple[int, int]) -> int:
    """GPU bytes of every texture :func:`render_targets` lists, without aliasing."""
    return sum(texture_bytes(spec, size) for spec, size in render_targets(effect, viewport))
