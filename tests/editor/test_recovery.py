"""Recovery copies and recent files without a window: which copies count as left by a crash."""

from __future__ import annotations

import os
import subprocess
import sys
import time

from nodegraph.document import Document, Node
from nodegraph.editor.files import Recovery, RecentFiles, _pid_alive


def test_a_killed_process_is_not_alive_even_before_it_is_reaped():
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    for _ in range(200):  # exited, not yet waited for: a zombie
        if not _pid_alive(proc.pid):
            break
        time.sleep(0.01)
    assert not _pid_alive(proc.pid)
    proc.wait()
    assert not _pid_alive(proc.pid)
    assert _pid_alive(os.getpid()) and _pid_alive(os.getppid())


def test_only_copies_of_editors_that_are_gone_are_orphans(tmp_path):
    doc = Document("g")
    doc.add_node(Node("screen", "screen", {}, (1, 2)))
    doc.path = tmp_path / "g.json"
    mine = Recovery(tmp_path)
    mine.write(doc)
    running = Recovery(tmp_path, pid=os.getppid())  # a live process: its editor may still be open
    running.write(doc)
    dead = Recovery(tmp_path, pid=999999999)
    dead.write(doc)
    assert mine.orphans() == [dead.path]
    restored = mine.restore(dead.path)
    assert restored.snapshot() == doc.snapshot() and restored.path == tmp_path / "g.json"
    mine.discard(dead.path)
    assert mine.orphans() == [] and not dead.path.exists()


def test_recent_list_survives_a_damaged_file_and_keeps_its_limit(tmp_path):
    path = tmp_path / "recent.json"
    path.write_text("{not json")
    recent = RecentFiles(path, limit=3)
    assert recent.items() == []
    for i in range(5):
        f = tmp_path / f"g{i}.json"
        f.write_text("{}")
        recent.add(f)
    assert [p.name for p in recent.items()] == ["g4.json", "g3.json", "g2.json"]
    (tmp_path / "g3.json").unlink()
    assert [p.name for p in RecentFiles(path).items()] == ["g4.json", "g2.json"]
