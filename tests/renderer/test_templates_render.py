"""The editor's templates (File > New from template) compile and draw what they say, on real OpenGL."""

from __future__ import annotations

import numpy as np
import pytest
from renderer_helpers import render_once

from nodegraph.compiler import compile_document
from nodegraph.templates import TEMPLATES_DIR, list_templates, load_template

pytestmark = pytest.mark.gl

SIZE = (160, 120)


def _render(name, gl_ctx) -> np.ndarray:
    result = compile_document(load_template(name))
    assert [d.message for d in result.diagnostics if d.severity == "error"] == []
    return render_once(gl_ctx, result.effect, size=SIZE, base_dir=TEMPLATES_DIR)


def test_both_templates_are_listed_and_open_untitled():
    assert list_templates()[:2] == ["post_effect", "surface_effect"]
    assert load_template("post_effect").path is None


def test_the_post_effect_inverts_the_lit_scene_and_the_surface_effect_shades_it(gl_ctx):
    post = _render("post_effect", gl_ctx)
    surface = _render("surface_effect", gl_ctx)
    # the top rows are background: cleared black in the surface effect, inverted to white by the post effect
    assert surface[:8, :, :3].max() < 10
    assert post[:8, :, :3].min() > 245
    # the scene itself is there and shaded (not a flat image)
    assert surface[40:, :, :3].std() > 20 and post[40:, :, :3].std() > 20
    # the post effect's lower half is the inverse of a lit scene like the surface effect's (same scene and camera)
    assert abs(float(post[60:, :, :3].mean()) - (255 - float(surface[60:, :, :3].mean()))) < 60


def test_an_unknown_template_is_refused_with_the_names_there_are():
    from nodes.errors import GraphFormatError

    with pytest.raises(GraphFormatError, match="post_effect"):
        load_template("nope")
