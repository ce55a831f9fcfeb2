"""Clean shutdown of ``saferad campaign run``: SIGTERM to the parent, Ctrl-C's SIGINT to the
process group and SIGKILL of the parent leave no process of the tree behind within 2 s;
SIGINT and SIGTERM keep the finished episodes, say how many are stored and how to resume,
and exit 130 / 143.

Processes are found through /proc (Linux): the descendants are listed while the campaign
runs, then each must be gone (no /proc entry, or a zombie: dead, waiting to be reaped by a
parent that is not ours).
"""

from __future__ import annotations

import os
import re
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")


def _stat(pid: int) -> tuple[str, int] | None:
    """(state, parent pid) of ``pid``, None if it does not exist."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except (FileNotFoundError, ProcessLookupError):
        return None
    fields = text[text.rindex(")") + 2:].split()  # after "pid (comm) "
    return fields[0], int(fields[1])


def descendants(root: int) -> set[int]:
    children: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            st = _stat(int(entry.name))
            if st is not None:
                children.setdefault(st[1], []).append(int(entry.name))
    out, todo = set(), [root]
    while todo:
        for c in children.get(todo.pop(), []):
            out.add(c)
            todo.append(c)
    return out


def alive(pids: set[int]) -> set[int]:
    return {p for p in pids if (st := _stat(p)) is not None and st[0] not in "ZX"}


def stored(store: Path) -> int:
    if not store.exists():
        return 0
    try:
        with sqlite3.connect(f"file:{store}?mode=ro", uri=True, timeout=5) as db:
            return db.execute("SELECT COUNT(*) FROM episodes").fetchone()[0]
    except sqlite3.OperationalError:
        return 0


def _default_signals() -> None:
    """The child starts with default SIGINT/SIGTERM even if this test runs with them ignored
    (a background job of a script): an ignored signal stays ignored by design."""
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, signal.SIG_DFL)


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT, signal.SIGKILL],
                         ids=["SIGTERM", "SIGINT", "SIGKILL"])
def test_signal_leaves_no_process_behind(tmp_path, sig):
    campaign = tmp_path / "c.toml"  # far more episodes than run before the signal
    campaign.write_text('seeds = 400\nstacks = ["blind"]\n[[scenario]]\nname = "cpra_m"\n')
    store = tmp_path / "r.sqlite"
    proc = subprocess.Popen([sys.executable, "-m", "scenarios.cli", "campaign", "run",
                             str(campaign), "--out", str(store), "--workers", "2"],
                            start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, preexec_fn=_default_signals)
    try:
        deadline = time.time() + 90
        tree: set[int] = set()
        while time.time() < deadline and proc.poll() is None:
            tree |= descendants(proc.pid)
            if stored(store) >= 1 and len(alive(tree)) >= 3:
                break
            time.sleep(0.05)
        tree |= descendants(proc.pid)
        assert len(alive(tree)) >= 3, "expected two workers and the resource tracker"
        t0 = time.perf_counter()
        if sig == signal.SIGINT:  # Ctrl-C: the whole foreground group, workers included
            os.killpg(proc.pid, sig)
        else:  # the parent only, as a user's `kill PID` does
            os.kill(proc.pid, sig)
        proc.wait(timeout=10)
        while alive(tree) and time.perf_counter() - t0 < 5:
            time.sleep(0.02)
        elapsed = time.perf_counter() - t0
        assert not alive(tree), f"left behind: {sorted(alive(tree))}"
        assert elapsed < 2.0, f"tree gone after {elapsed:.2f} s"
        err = proc.stderr.read()
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    if sig == signal.SIGKILL:
        assert proc.returncode == -signal.SIGKILL
        return
    assert proc.returncode == {signal.SIGTERM: 143, signal.SIGINT: 130}[sig]
    last = err.strip().splitlines()[-1]
    m = re.search(r"stopped by (SIG\w+): \d+ episodes run now, (\d+) of 400 stored in "
                  r"(\S+), (\d+) not run; run the same command again to resume", last)
    assert m, last
    assert m.group(1) == signal.Signals(sig).name and m.group(3) == str(store)
    n = int(m.group(2))
    assert 1 <= n < 400 and stored(store) == n  # finished episodes kept, queue cancelled
    assert int(m.group(4)) == 400 - n
