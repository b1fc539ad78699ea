"""The README gallery: every example graph rendered small into ``docs/gallery/``.

``python -m nodegraph.gallery`` (``make gallery``) compiles and renders each
graph of ``examples/`` headless, writes ``docs/gallery/NAME.png``, and
rewrites the table between the ``<!-- gallery:start -->`` and
``<!-- gallery:end -->`` markers of ``README.md`` so that the page shows
exactly the images there are, each with its example's name and the start of
its description.

This is an application-layer script: it drives the compiler and the
renderer and touches only the gallery folder and that one README section.
It never edits an example graph and imports no GUI.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

from codegen.errors import PassgraphError
from nodegraph.compiler import compile_document
from nodegraph.examples import examples_dir, list_examples
from nodegraph.fileformat import load

ROOT = Path(__file__).resolve().parents[1]
GALLERY_DIR = ROOT / "docs" / "gallery"
README = ROOT / "README.md"
START, END = "<!-- gallery:start -->", "<!-- gallery:end -->"
DEFAULT_SIZE = (320, 240)
COLUMNS = 3

# The thesis's order (chapter 2): lighting, shadows, occlusion, glow, antialiasing,
# depth of field, shading strategies, reflectance models; other graphs follow by name.
ORDER = ("phong", "shadow_mapping", "shadow_pcf", "shadow_vsm", "ssao", "hbao", "glow", "bloom", "blur",
         "fxaa", "mlaa", "msaa", "ssaa", "dof", "deferred", "zprepass", "toon", "oren_nayar", "cook_torrance")


def gallery_names(names=None) -> list[str]:
    """The examples to show, in gallery order (``names`` restricts them)."""
    available = list_examples()
    chosen = available if not names else [n for n in names if n in available]
    ranked = {name: i for i, name in enumerate(ORDER)}
    return sorted(chosen, key=lambda n: (ranked.get(n, len(ORDER)), n))


def summary(text: str, limit: int = 90) -> str:
    """A caption from a description: its first sentence, cut to about ``limit`` characters.

    A long sentence is cut at its last colon or semicolon before the limit,
    else at its last comma, else at a word, so the caption stays a phrase.

    Examples
    --------
    >>> summary("Fast approximate antialiasing. The scene is rendered once.")
    'Fast approximate antialiasing'
    >>> summary("Glow as in the thesis: the surface pass renders the lit scene and more", 40)
    'Glow as in the thesis'
    """
    text = " ".join(text.split())
    m = re.match(r"(.+?[^A-Z.])\.(\s|$)", text)
    sentence = (m.group(1) if m else text).strip()
    if len(sentence) <= limit:
        return sentence
    head = sentence[:limit]
    for marks in ((":", ";"), (",",)):
        cut = max(head.rfind(mark) for mark in marks)
        if cut > 10:
            return head[:cut].rstrip()
    return head[:head.rfind(" ")].rstrip() + " …"


def render_gallery(names=None, out_dir: Path = GALLERY_DIR, size=DEFAULT_SIZE, log=print) -> list[dict]:
    """Render each example to ``out_dir/NAME.png``.

    Parameters
    ----------
    names : list of str, optional
        Example names (default: all of them).
    out_dir : Path
        Where the PNGs go (created if missing).
    size : (int, int)
        Image size in pixels.
    log : callable
        Receives one line per example.

    Returns
    -------
    list of dict
        Per example: ``name``, ``title`` (the graph's name), ``summary`` (first
        sentence of its description), ``image`` (path) or ``error`` (why it
        could not be rendered).
    """
    from renderer.context import create_headless, release
    from renderer.effect_renderer import EffectRenderer

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    rows = []
    ctx = create_headless()
    try:
        for name in gallery_names(names):
            path = examples_dir() / f"{name}.json"
            row = {"name": name, "title": name, "summary": ""}
            try:
                doc = load(path)
                row["title"], row["summary"] = doc.name, summary(doc.description)
                compiled = compile_document(doc)
                r = EffectRenderer(ctx, compiled.effect, size=size, base_dir=path.parent)
                try:
                    r.build(sources=compiled.sources)
                    r.frame(0.0)
                    row["image"] = r.save_png(out_dir / f"{name}.png")
                finally:
                    r.release()
                log(f"{name}: {row['image']}")
            except (PassgraphError, OSError) as exc:
                row["error"] = str(exc)
                log(f"{name}: not rendered: {exc}")
            rows.append(row)
    finally:
        release(ctx)
    return rows


def gallery_markdown(rows: list[dict], image_dir: str = "docs/gallery", columns: int = COLUMNS) -> str:
    """The README table: ``columns`` images a row, each captioned with its name and summary.

    Example
    -------
    >>> print(gallery_markdown([{"name": "fxaa", "title": "FXAA", "summary": "Antialiasing", "image": "x"}]))
    | | | |
    |---|---|---|
    | ![FXAA](docs/gallery/fxaa.png)<br>**FXAA** (`examples/fxaa.json`)<br>Antialiasing |  |  |
    """
    cells = []
    for row in rows:
        if "image" not in row:
            continue
        cell = (f"![{row['title']}]({image_dir}/{row['name']}.png)<br>**{row['title']}** "
                f"(`examples/{row['name']}.json`)")
        if row.get("summary"):
            cell += f"<br>{row['summary']}"
        cells.append(cell)
    lines = ["|" + " |" * columns, "|" + "---|" * columns]
    for i in range(0, len(cells), columns):
        chunk = cells[i:i + columns] + [""] * (columns - len(cells[i:i + columns]))
        lines.append("| " + " | ".join(chunk) + " |")
    return "\n".join(lines)


def update_readme(table: str, readme: Path = README) -> bool:
    """Replace the text between the gallery markers of ``readme`` by ``table``.

    Returns
    -------
    bool
        True when the file changed.

    Raises
    ------
    PassgraphError
        When the README lacks the two markers.
    """
    text = Path(readme).read_text(encoding="utf-8")
    start, end = text.find(START), text.find(END)
    if start < 0 or end < start:
        raise PassgraphError(f"{readme} has no '{START}' ... '{END}' section to put the gallery in")
    new = text[:start + len(START)] + "\n" + table + "\n" + text[end:]
    if new == text:
        return False
    Path(readme).write_text(new, encoding="utf-8")
    return True


def _size(text: str) -> tuple[int, int]:
    m = re.fullmatch(r"(\d+)x(\d+)", text)
    if not m or not all(0 < int(v) <= 4096 for v in m.groups()):
        raise argparse.ArgumentTypeError(f"size must be WIDTHxHEIGHT with sides from 1 to 4096, got {text!r}")
    return int(m.group(1)), int(m.group(2))


def main(argv=None) -> int:
    """Render the gallery and refresh the README's gallery table; 0 when every example rendered."""
    parser = argparse.ArgumentParser(prog="python -m nodegraph.gallery", description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", help="examples to render (default: all)")
    parser.add_argument("--size", type=_size, default=DEFAULT_SIZE, help="WxH (default 320x240)")
    parser.add_argument("--out", type=Path, default=GALLERY_DIR, help="folder for the PNGs")
    parser.add_argument("--no-readme", action="store_true", help="leave README.md alone")
    args = parser.parse_args(argv)
    unknown = [n for n in args.names if n not in list_examples()]
    if unknown:
        print(f"unknown example(s): {', '.join(unknown)} (known: {', '.join(list_examples())})", file=sys.stderr)
        return 2
    rows = render_gallery(args.names or None, args.out, args.size)
    if not args.no_readme and not args.names:
        try:
            changed = update_readme(gallery_markdown(rows))
        except PassgraphError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 1
        print(f"README.md gallery {'updated' if changed else 'unchanged'}")
    failed = [r["name"] for r in rows if "error" in r]
    if failed:
        print(f"not rendered: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
