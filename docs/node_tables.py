"""Write the node-type tables of docs/format.md from the node registry.

Run ``python docs/node_tables.py`` after adding or changing a node type; it
rewrites the part of ``docs/format.md`` between the ``node tables`` markers.
``tests/nodegraph/test_fileformat.py`` fails while the page and the registry
disagree. Reads the registry only; writes nothing but that page.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "format.md"
BEGIN = "<!-- node tables: begin (written by docs/node_tables.py from the registry; do not edit) -->"
END = "<!-- node tables: end -->"


def _cell(text) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _default(value) -> str:
    if value is None:
        return "null"
    return f"`{_cell(json.dumps(value))}`"


def _allowed(spec) -> str:
    if spec.choices:
        return ", ".join(f"`{c}`" for c in spec.choices)
    parts = []
    if spec.minimum is not None:
        parts.append(f">= {spec.minimum:g}")
    if spec.maximum is not None:
        parts.append(f"<= {spec.maximum:g}")
    return ", ".join(parts)


def _overrides(cls, name: str) -> bool:
    from nodes.registry import NodeType

    return any(name in vars(k) for k in cls.__mro__ if k is not NodeType and issubclass(k, NodeType))


def _pins(title: str, specs, dynamic: bool, outputs: bool) -> list[str]:
    if not specs and not dynamic:
        return [f"{title}: none.", ""]
    lines = [f"{title}{' (with the default parameters; they follow the parameters)' if dynamic else ''}:", ""]
    if not specs:
        return lines + ["none with the default parameters.", ""]
    lines += ["| pin | type | links | notes |", "|---|---|---|---|"]
    for p in specs:
        if outputs:
            links = "any number" if p.multi else "one"
        else:
            links = ("any number" if p.multi else "one") + ("" if p.optional else ", required")
        lines.append(f"| `{p.name}` | `{p.type}` | {links} | {_cell(p.doc)} |")
    return lines + [""]


def node_tables() -> str:
    """The Markdown of every registered node type, by category in registration order."""
    sys.path.insert(0, str(ROOT))
    import nodes  # noqa: F401  (registers the node types)
    from nodes.registry import all_types

    types = all_types()
    categories: dict[str, list] = {}
    for cls in types.values():
        categories.setdefault(cls.category, []).append(cls)
    lines = [BEGIN, ""]
    for category, members in categories.items():
        lines += [f"### {category.capitalize()}", ""]
        for cls in members:
            lines += [f"#### `{cls.type_name}`", ""]
            about = f"Role `{cls.role}`, version {cls.version}."
            if cls.aliases:
                about += " Also loads as " + ", ".join(f"`{a}`" for a in cls.aliases) + "."
            doc = (cls.doc or (cls.__doc__ or "").strip().splitlines()[0]).strip()
            lines += [f"{doc} {about}".strip(), ""]
            if cls.params:
                lines += ["| parameter | kind | default | allowed | notes |", "|---|---|---|---|---|"]
                for p in cls.params:
                    lines.append(f"| `{p.name}` | {p.kind} | {_default(p.default)} | {_allowed(p)} | {_cell(p.doc)} |")
                lines.append("")
            else:
                lines += ["No parameters.", ""]
            defaults = cls.defaults()
            lines += _pins("Input pins", cls.inputs(defaults), _overrides(cls, "inputs"), outputs=False)
            lines += _pins("Output pins", cls.outputs(defaults), _overrides(cls, "outputs"), outputs=True)
    lines.append(END)
    return "\n".join(lines)


def rewrite(page: Path = PAGE) -> bool:
    """Put the current tables into ``page``; return whether it changed."""
    text = page.read_text(encoding="utf-8")
    start, end = text.index(BEGIN), text.index(END) + len(END)
    new = text[:start] + node_tables() + text[end:]
    if new != text:
        page.write_text(new, encoding="utf-8")
    return new != text


if __name__ == "__main__":
    print(f"{PAGE}: {'updated' if rewrite() else 'already up to date'}")
