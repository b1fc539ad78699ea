"""Stand-ins for the editor window in tests that run without one: plain data, no Dear PyGui.

A helper module, not a test file: :class:`FakeWindow` is the edit actions'
Feedback, :class:`FakeSessionWindow` adds what the document session tells
the window, and :class:`FakeDialogs` holds questions and file choosers open
for the test to answer.
"""

from __future__ import annotations

from nodegraph.document import Document, Link


class FakeWindow:
    """The actions' Feedback as plain data: what is selected and dragged, and what was said."""

    def __init__(self):
        self.statuses: list[str] = []
        self.refusals: list[str] = []
        self.selected: list[str] = []
        self.links: list[Link] = []
        self.moved: dict[str, tuple[float, float]] = {}
        self.focused: list[str] = []
        self.refreshes = 0
        self.clipboard = ""

    def set_status(self, message, level="info"):
        self.statuses.append(message)

    def refuse(self, reason):
        self.refusals.append(reason)

    def selection(self):
        return list(self.selected)

    def selected_links(self):
        return list(self.links)

    def clear_selection(self):
        self.selected, self.links = [], []

    def moved_nodes(self):
        # like the canvas: a drag is reported until the document has the new positions
        moved, self.moved = self.moved, {}
        return moved

    def focus_node(self, node_id):
        self.focused.append(node_id)

    def refresh_fields(self):
        self.refreshes += 1

    def clipboard_text(self):
        return self.clipboard

    def set_clipboard_text(self, text):
        self.clipboard = text


class FakeSessionWindow(FakeWindow):
    """The window as the session sees it: documents shown, titles, recent lists and the log."""

    def __init__(self):
        super().__init__()
        self.actions = None  # the EditActions whose document it shows (set once they are made)
        self.logged: list[tuple[str, str]] = []
        self.titles: list[str] = []
        self.recent: list = []
        self.shown: list[tuple[Document, bool]] = []

    def log(self, message, level="info"):
        self.logged.append((message, level))

    def show_document(self, doc, dirty):
        self.shown.append((doc, dirty))
        self.actions.set_document(doc)
        if dirty:
            self.actions.stack.mark_dirty()

    def show_recent(self, paths):
        self.recent = list(paths)

    def show_title(self, title):
        self.titles.append(title)


class FakeDialogs:
    """Questions and file dialogs left open for the test to answer."""

    def __init__(self):
        self.question: tuple[str, str, dict] | None = None
        self.chooser: tuple[str, object] | None = None

    def ask(self, title, text, answers):
        self.question = (title, text, answers)

    def choose_open(self, on_chosen):
        self.chooser = ("open", on_chosen)

    def choose_save(self, on_chosen):
        self.chooser = ("save", on_chosen)

    def answer(self, label):
        title, text, answers = self.question
        self.question = None
        answers[label]()
