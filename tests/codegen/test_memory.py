"""GPU memory of an effect's render targets from the IR alone: which textures, their sizes and bytes."""

from __future__ import annotations

from codegen.ir import Effect, InputSpec, OutputSpec, Pass, RenderState, Size, Stencil, TextureSpec
from codegen.memory import PRIVATE_DEPTH, effect_bytes, mip_levels, render_targets, texture_bytes


def test_texture_bytes_counts_mips_samples_and_resolve():
    assert texture_bytes(TextureSpec("a", format="rgba16f"), (8, 8)) == 8 * 8 * 8
    assert texture_bytes(TextureSpec("a", format="r8", mipmaps=True), (4, 4)) == 16 + 4 + 1
    assert texture_bytes(TextureSpec("a", format="depth32f", samples=4), (2, 2)) == 2 * 2 * 4 * 4 + 2 * 2 * 4


def test_a_mip_chain_halves_each_side_down_to_one_texel():
    assert mip_levels((8, 2), True) == [(8, 2), (4, 1), (2, 1), (1, 1)]
    assert mip_levels((8, 2), False) == [(8, 2)]


def _effect() -> Effect:
    color = TextureSpec("color", format="rgba8", samples=4)
    half = TextureSpec("half", format="rgba16f", size=Size(scale=0.5), mipmaps=True)
    image = TextureSpec("photo", image="/x/photo.png")
    unused = TextureSpec("unused", format="rgba32f")
    surface = Pass("surface", kind="3d", state=RenderState(stencil=Stencil()), outputs=(OutputSpec(color, ""),),
                   origin="surface_node")
    post = Pass("post", kind="2d", inputs=(InputSpec(color), InputSpec(image)), outputs=(OutputSpec(half, ""),))
    return Effect("e", passes=(surface, post),
                  textures={t.name: t for t in (color, half, image, unused)}, screen="half")


def test_render_targets_are_the_touched_rendered_textures_then_private_depth_buffers():
    found = [(spec.name, spec.format, spec.samples, size) for spec, size in render_targets(_effect(), (64, 32))]
    assert found == [
        ("color", "rgba8", 4, (64, 32)),
        ("half", "rgba16f", 0, (32, 16)),
        (PRIVATE_DEPTH.format(index=0), "depth24_stencil8", 4, (64, 32)),   # samples of the pass's outputs
    ]


def test_effect_bytes_is_the_sum_over_the_render_targets_without_aliasing():
    color = 64 * 32 * 4 * (4 + 1)                                          # four samples and the resolve copy
    half = (32 * 16 + 16 * 8 + 8 * 4 + 4 * 2 + 2 * 1 + 1 * 1) * 8          # every mip level
    depth = 64 * 32 * 4 * (4 + 1)
    assert effect_bytes(_effect(), (64, 32)) == color + half + depth
