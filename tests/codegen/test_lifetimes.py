"""Texture lifetimes (codegen.lifetimes): first writer to last access, the textures that outlive the passes,
and the IR form combining uses."""

from __future__ import annotations

from codegen.ir import InputSpec, OutputSpec, Pass, TextureSpec
from codegen.lifetimes import lifetimes, pass_lifetimes


def test_a_lifetime_runs_from_the_first_writer_to_the_last_reader_or_writer():
    spans = lifetimes([(["a", "long"], []), (["b"], ["a"]), (["b"], []), (["c"], ["long"])])
    assert spans == {"a": (0, 1), "long": (0, 3), "b": (1, 2), "c": (3, 3)}


def test_a_read_before_the_first_write_does_not_start_the_lifetime():
    assert lifetimes([([], ["t"]), (["t"], []), (["u"], [])]) == {"t": (1, 1), "u": (2, 2)}


def test_textures_to_the_end_last_to_the_last_pass_and_unwritten_ones_have_none():
    spans = lifetimes([(["shown"], ["image"]), (["kept"], ["shown"]), (["tmp"], [])], to_end={"shown", "kept"})
    assert spans == {"shown": (0, 2), "kept": (1, 2), "tmp": (2, 2)}
    assert list(spans) == ["shown", "kept", "tmp"]  # in the order of the first writes


def test_ir_passes_write_their_outputs_and_depth_and_read_their_inputs():
    depth, color, blurred = TextureSpec("depth", format="depth24"), TextureSpec("color"), TextureSpec("blurred")
    passes = (
        Pass("geometry", outputs=(OutputSpec(color, "color = vec4(1.0);"),), depth=depth),
        Pass("blur", kind="2d", inputs=(InputSpec(color), InputSpec(depth)),
             outputs=(OutputSpec(blurred, "blurred = texture(color, texcoord);"),)),
    )
    assert pass_lifetimes(passes) == {"color": (0, 1), "depth": (0, 1), "blurred": (1, 1)}
    assert pass_lifetimes(passes, to_end={"color"}) == {"color": (0, 1), "depth": (0, 1), "blurred": (1, 1)}
    assert pass_lifetimes(passes[:1], to_end={"color"}) == {"color": (0, 0), "depth": (0, 0)}
