"""The editor's command model under random edits, without a GUI: refused or done, and always undoable and savable.

A state machine draws edits (add and remove nodes, link and unlink, set a
parameter, rename, move, change settings and the name, paste clipboard text,
duplicate) with undo, redo, pauses that end a merge window, and seals.
Every edit either is done or raises a :class:`codegen.diagnostics.PassgraphError`
leaving the document as it was, and after every step:

* the document saves, and the saved text loads and saves to the same text;
* undo brings back exactly the text before the step, and redo the text after it;
* the checks' diagnostics are in the documented one-line form.
"""

from __future__ import annotations

from diagnostics import assert_well_formed
from hypothesis import settings
from hypothesis import strategies as st
from hypothesis.stateful import RuleBasedStateMachine, initialize, invariant, rule
from strategies import (
    EXAMPLE_DATA,
    IDENTIFIERS,
    INPUT_PINS,
    ODD_STRINGS,
    OUTPUT_PINS,
    PARAMS,
    PIN_NAMES,
    TYPES,
    clipboard_texts,
    edit_values,
    keys,
    positions,
    to_text,
)
from tally import EDIT_CASES, LONG, count

from codegen.diagnostics import PassgraphError
from nodegraph import clipboard, fileformat
from nodegraph.checks import check_document
from nodegraph.commands import (
    AddLink,
    AddNode,
    MoveNodes,
    RemoveLink,
    RemoveNodes,
    RenameNode,
    SetMeta,
    SetParam,
    remove_selection,
)
from nodegraph.document import Link, Node
from nodegraph.undo import UndoStack

ids = st.one_of(IDENTIFIERS, st.sampled_from(ODD_STRINGS[:24]))
META_KEYS = ["name", "description", "settings.size", "settings.glsl", "settings.allow_outside_paths",
             "settings.colour", "title"]
META_VALUES = st.one_of(edit_values, st.none(), st.sampled_from(["330", "410", "300es", "460", True, False]),
                        st.lists(st.integers(-1, 5000), min_size=2, max_size=2), st.text(max_size=10))


class Clock:
    """The undo stack's time: steps of the machine move it on, so merges happen and end."""

    def __init__(self):
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


class Editing(RuleBasedStateMachine):
    """A document, its undo stack, and the saved text of every state the stack can go back or forth to."""

    def __init__(self):
        super().__init__()
        self.clock = Clock()
        self.doc = None
        self.stack = None
        self.done: list[str] = []    # the text after 0, 1 ... len(stack) steps
        self.undone: list[str] = []  # the texts redo goes back to, last first

    @initialize(name=st.sampled_from(sorted(EXAMPLE_DATA)))
    def open_an_example(self, name):
        self.doc = fileformat.loads(to_text(EXAMPLE_DATA[name]))
        self.stack = UndoStack(self.doc, clock=self.clock)
        self.done = [fileformat.dumps(self.doc)]
        count("editing cases")

    # ---- running one edit ---------------------------------------------------
    def _push(self, make):
        """Make a command with ``make()`` and push it; a refusal must change nothing."""
        # the text now: the invariants after the last step found that the document saves as it
        before, steps = self.done[-1], len(self.stack)
        try:
            command = make()
            self.stack.push(command)
        except PassgraphError as exc:
            assert_well_formed(exc.diagnostics)
            assert fileformat.dumps(self.doc) == before, "a refused edit changed the document"
            assert len(self.stack) == steps
            return
        after = fileformat.dumps(self.doc)
        if len(self.stack) == steps + 1:
            self.done.append(after)
            self.undone.clear()
        elif len(self.stack) == steps:
            if after != before:  # merged into the last step
                self.done[-1] = after
                self.undone.clear()
        else:  # a merged burst that ended where it began is dropped
            assert len(self.stack) == steps - 1
            self.done.pop()
            self.undone.clear()
            assert after == self.done[-1]

    def _node_ids(self) -> list[str]:
        return sorted(self.doc.nodes)

    # ---- edits ----------------------------------------------------------------
    @rule(data=st.data(), node_type=st.one_of(st.sampled_from(TYPES), ids), pos=positions)
    def add_node(self, data, node_type, pos):
        names = PARAMS.get(node_type, [])
        params = data.draw(st.dictionaries(st.sampled_from(names) | keys if names else keys, edit_values, max_size=3))
        node_id = data.draw(st.one_of(st.just(self.doc.unique_id(node_type)), ids))
        self._push(lambda: AddNode(Node(node_id, node_type, params, pos)))

    @rule(data=st.data())
    def remove_nodes(self, data):
        chosen = data.draw(st.lists(st.sampled_from(self._node_ids()) | ids, max_size=3)) if self.doc.nodes else []
        self._push(lambda: RemoveNodes(chosen) if data.draw(st.booleans()) else remove_selection(self.doc, chosen))

    @rule(data=st.data())
    def link(self, data):
        if not self.doc.nodes:
            return
        src = data.draw(st.sampled_from(self._node_ids()))
        dst = data.draw(st.sampled_from(self._node_ids()) | ids)
        src_pin = data.draw(st.sampled_from(OUTPUT_PINS.get(self.doc.nodes[src].type) or PIN_NAMES) | ids)
        dst_type = self.doc.nodes[dst].type if dst in self.doc.nodes else ""
        dst_pin = data.draw(st.sampled_from(INPUT_PINS.get(dst_type) or PIN_NAMES))
        self._push(lambda: AddLink(Link(src, src_pin, dst, dst_pin)))

    @rule(data=st.data())
    def unlink(self, data):
        if self.doc.links:
            link = data.draw(st.sampled_from(self.doc.links))
            self._push(lambda: RemoveLink(link) if data.draw(st.booleans()) else remove_selection(self.doc, (), [link]))

    @rule(data=st.data(), value=edit_values)
    def set_param(self, data, value):
        if not self.doc.nodes:
            return
        node_id = data.draw(st.sampled_from(self._node_ids()))
        names = PARAMS.get(self.doc.nodes[node_id].type, [])
        key = data.draw(st.sampled_from(names) | keys if names else keys)
        self._push(lambda: SetParam.of(self.doc, node_id, key, value))

    @rule(data=st.data(), new_id=ids)
    def rename(self, data, new_id):
        if self.doc.nodes:
            old = data.draw(st.sampled_from(self._node_ids()))
            new = data.draw(st.sampled_from([new_id, f"{old}_x", old] + self._node_ids()[:2]))
            self._push(lambda: RenameNode(old, new))

    @rule(data=st.data(), mergeable=st.booleans())
    def move(self, data, mergeable):
        if self.doc.nodes:
            chosen = data.draw(st.lists(st.sampled_from(self._node_ids()), min_size=1, max_size=3, unique=True))
            moves = {nid: data.draw(positions) for nid in chosen}
            self._push(lambda: MoveNodes.to(self.doc, moves, mergeable=mergeable))

    @rule(key=st.sampled_from(META_KEYS), value=META_VALUES)
    def set_meta(self, key, value):
        self._push(lambda: SetMeta.of(self.doc, key, value))

    @rule(data=st.data(), at=st.none() | st.tuples(st.floats(), st.floats()))
    def paste(self, data, at):
        copied = clipboard.copy_nodes(self.doc, self.doc.nodes)["nodes"]
        text = data.draw(clipboard_texts(copied))

        def make():
            pasted = clipboard.from_text(text)
            return clipboard.paste_command(self.doc, pasted, at=at)[0]

        self._push(make)

    @rule(data=st.data())
    def duplicate(self, data):
        if self.doc.nodes:
            chosen = data.draw(st.lists(st.sampled_from(self._node_ids()), min_size=1, max_size=3))
            self._push(lambda: clipboard.duplicate_command(self.doc, chosen)[0])

    # ---- the stack ----------------------------------------------------------------
    @rule()
    def undo(self):
        if self.stack.can_undo:
            self.stack.undo()
            self.undone.append(self.done.pop())
            assert fileformat.dumps(self.doc) == self.done[-1], "undo did not restore the document exactly"
        else:
            assert self.stack.undo() is None

    @rule()
    def redo(self):
        if self.stack.can_redo:
            self.stack.redo()
            self.done.append(self.undone.pop())
            assert fileformat.dumps(self.doc) == self.done[-1], "redo did not restore the document exactly"
        else:
            assert self.stack.redo() is None

    @rule(seconds=st.sampled_from([0.0, 0.2, 5.0]))
    def wait(self, seconds):
        self.clock.t += seconds

    @rule()
    def seal(self):
        self.stack.seal()

    # ---- after every step -----------------------------------------------------------
    @invariant()
    def the_document_saves_and_the_text_loads(self):
        if self.doc is None:
            return
        text = fileformat.dumps(self.doc)
        assert text == self.done[-1]
        count("editing states")  # the example opened, then one after each step
        assert fileformat.dumps(fileformat.loads(text)) == text
        assert len(self.done) == len(self.stack) + 1 and len(self.undone) == self.stack.redo_count

    @invariant()
    def the_checks_speak_in_the_documented_form(self):
        if self.doc is not None:
            assert_well_formed(check_document(self.doc))


TestEditing = Editing.TestCase
if LONG:
    TestEditing.settings = settings(max_examples=EDIT_CASES)
