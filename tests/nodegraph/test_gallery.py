"""The README gallery script: captions, table, the README section it owns, and rendering."""

from __future__ import annotations

import numpy as np
import pytest

from codegen.diagnostics import PassgraphError
from nodegraph import gallery


def test_summary_takes_the_first_sentence_and_cuts_long_ones_at_a_clause():
    assert gallery.summary("Depth of field by reverse mapping. The scene is rendered.") == \
        "Depth of field by reverse mapping"
    long = "High dynamic range: the surface pass renders into a half-float target where bright lamps exceed 1."
    assert gallery.summary(long) == "High dynamic range"
    assert gallery.summary("a " * 60).endswith(" …")
    # initials inside a sentence do not end it
    assert gallery.summary("The model of M. Oren and S. Nayar. Then more.") == "The model of M. Oren and S. Nayar"


def test_gallery_order_follows_the_thesis_then_names():
    names = gallery.gallery_names()
    assert names.index("phong") < names.index("shadow_mapping") < names.index("fxaa") < names.index("dof")
    assert names.index("dof") < names.index("deferred") < names.index("cook_torrance")
    unranked = [n for n in names if n not in gallery.ORDER]
    assert unranked == sorted(unranked)
    assert gallery.gallery_names(["toon", "fxaa", "nonexistent"]) == ["fxaa", "toon"]


def test_markdown_table_has_three_columns_and_skips_failed_examples():
    rows = [{"name": f"e{i}", "title": f"E{i}", "summary": "s", "image": "x"} for i in range(4)]
    rows.insert(1, {"name": "bad", "title": "Bad", "summary": "", "error": "no"})
    lines = gallery.gallery_markdown(rows).splitlines()
    assert lines[1] == "|---|---|---|"
    assert len(lines) == 4  # header, rule, a full row and a row with one image
    assert all(line.count("|") == 4 for line in lines)
    assert "bad" not in "\n".join(lines)
    assert "![E3](docs/gallery/e3.png)<br>**E3** (`examples/e3.json`)<br>s" in lines[3]


def test_update_readme_rewrites_only_its_section(tmp_path):
    readme = tmp_path / "README.md"
    readme.write_text(f"# Title\n\n## Gallery\n\n{gallery.START}\nold\n{gallery.END}\n\n## Next\ntext\n")
    assert gallery.update_readme("| new |", readme) is True
    assert readme.read_text() == f"# Title\n\n## Gallery\n\n{gallery.START}\n| new |\n{gallery.END}\n\n## Next\ntext\n"
    assert gallery.update_readme("| new |", readme) is False


def test_update_readme_without_markers_names_them(tmp_path):
    readme = tmp_path / "README.md"
    readme.write_text("# Title\n")
    with pytest.raises(PassgraphError, match="gallery:start"):
        gallery.update_readme("| x |", readme)


def test_the_readme_has_the_gallery_section():
    text = gallery.README.read_text(encoding="utf-8")
    assert "## Gallery" in text and gallery.START in text and gallery.END in text
    section = text[text.index(gallery.START):text.index(gallery.END)]
    for name in ("fxaa", "dof", "deferred", "toon"):
        assert f"docs/gallery/{name}.png" in section
        assert (gallery.GALLERY_DIR / f"{name}.png").is_file()


@pytest.mark.gl
def test_render_gallery_writes_one_png_per_example_at_the_size_asked(ctx, tmp_path):
    from PIL import Image

    lines = []
    rows = gallery.render_gallery(["toon", "msaa"], tmp_path, (64, 48), log=lines.append)
    assert [r["name"] for r in rows] == ["msaa", "toon"]
    assert all("error" not in r for r in rows)
    for name in ("msaa", "toon"):
        img = np.asarray(Image.open(tmp_path / f"{name}.png"))
        assert img.shape == (48, 64, 4)
        assert img[..., :3].std() > 10  # a picture, not a cleared target
    assert len(lines) == 2 and lines[0].startswith("msaa: ")


def test_main_refuses_an_unknown_example(capsys):
    assert gallery.main(["no_such_example"]) == 2
    assert "unknown example(s): no_such_example" in capsys.readouterr().err
