"""Starting graphs for a new effect: File > New from template in the editor.

Each template is a complete, working graph (``NAME.json`` in this folder)
that compiles and renders as it is, so a new effect starts from something
on screen instead of an empty canvas: ``post_effect`` (a 2D pass over the
lit default scene) and ``surface_effect`` (a 3D pass shading the default
scene's surfaces). A template opens as an untitled document: saving it
asks for a file, and the template itself is never written.

This module only finds and reads the files (through ``nodegraph.fileformat``).
"""

from __future__ import annotations

from pathlib import Path

from nodegraph import fileformat
from nodegraph.document import Document
from nodes.errors import GraphFormatError

TEMPLATES_DIR = Path(__file__).resolve().parent

#: Menu label of each template, in menu order.
TEMPLATE_LABELS = {
    "post_effect": "Post effect on the default scene",
    "surface_effect": "3D surface effect",
}


def list_templates() -> list[str]:
    """Names of the templates: the labelled ones in menu order, then any other file, sorted."""
    found = {p.stem for p in TEMPLATES_DIR.glob("*.json") if p.is_file()}
    return [n for n in TEMPLATE_LABELS if n in found] + sorted(found - set(TEMPLATE_LABELS))


def template_label(name: str) -> str:
    """What the menu calls template ``name``."""
    return TEMPLATE_LABELS.get(name, name.replace("_", " ").capitalize())


def load_template(name: str) -> Document:
    """A new, untitled document holding template ``name``.

    Raises
    ------
    GraphFormatError
        No template has that name (the message lists those there are).
    """
    path = TEMPLATES_DIR / f"{name}.json"
    if not path.is_file():
        raise GraphFormatError(f"no template called '{name}'; templates: {', '.join(list_templates()) or 'none'}")
    doc = fileformat.load(path)
    doc.path = None  # a new graph: Save asks where to put it
    return doc
