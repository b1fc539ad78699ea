"""Node types that tests define for themselves, in the registry only while a test needs them.

``with registered(Pulse, DoubleIt): ...`` registers the classes as a node
module's ``@register`` would, and takes them out of the registry again when
the block ends, however it ends, so that no other test (nor the generated
node tables of docs/format.md) ever sees them.
"""

from __future__ import annotations

from contextlib import contextmanager

from nodes import registry


@contextmanager
def registered(*classes):
    """Register ``classes`` (``NodeType`` subclasses) for the length of the ``with`` block."""
    added: list[str] = []
    try:
        for cls in classes:
            registry.register(cls)
            added.append(cls.type_name)
        yield
    finally:
        for name in added:
            del registry._TYPES[name]  # built-in types never leave, so the registry has no public way out
    assert not set(added) & set(registry.all_types())
