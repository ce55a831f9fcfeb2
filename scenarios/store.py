"""The results store: one SQLite row per finished episode, committed as it finishes.

The database runs in WAL mode; each episode is written in its own transaction, keyed
uniquely by ``(scenario, params, stack, planner, seed)`` (``params`` as canonical JSON:
sorted keys, no spaces). A process killed at any moment therefore loses nothing already
reported and can never write an episode twice. ``result`` is strict JSON: a NaN or an
infinity is written as ``null``.

Safety at the edges:

* only a saferad store is opened: an existing file must carry the ``episodes`` and ``meta``
  tables with ``meta.schema_version`` (and ``meta.format``, written by every store since
  provenance): anything else is refused (:class:`StoreError`, one line) before a byte is
  written;
* ``readonly=True`` (export, report) never writes: no tables, no WAL switch, no ``-wal`` /
  ``-shm`` files left next to the input;
* one writer at a time: a writer holds an exclusive ``flock`` on ``<store>-lock`` (an
  empty side file, kept) for its lifetime, released by the kernel however the process
  ends; a second writer is refused with a clear message;
* provenance lives in ``meta`` (:data:`PROVENANCE_KEYS`; see :mod:`scenarios.provenance`).
"""

from __future__ import annotations

import errno
import fcntl
import json
import math
import os
import sqlite3
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path as FsPath
from typing import Any

SCHEMA_VERSION = 1
FORMAT = "saferad-results"
EPISODE_COLUMNS = ("id", "scenario", "params", "stack", "planner", "seed", "status", "error",
                   "result", "finished_at")
#: meta keys a store carries besides schema_version and format (see README "Provenance")
PROVENANCE_KEYS = ("created_at", "campaigns", "runs")

SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS episodes (
    id INTEGER PRIMARY KEY,
    scenario TEXT NOT NULL,
    params TEXT NOT NULL,
    stack TEXT NOT NULL,
    planner TEXT NOT NULL,
    seed INTEGER NOT NULL,
    status TEXT NOT NULL CHECK (status IN ('ok', 'failed')),
    error TEXT,
    result TEXT,
    finished_at REAL NOT NULL,
    UNIQUE (scenario, params, stack, planner, seed)
);
"""


class StoreError(ValueError):
    """A store that cannot be opened or written as asked; the message is one line."""


class StoreBusy(StoreError):
    """Another process is writing to the store."""


def canonical_params(params: dict[str, Any]) -> str:
    """The key form of a parameter set: JSON with sorted keys and no spaces."""
    return json.dumps({k: float(v) for k, v in params.items()}, sort_keys=True,
                      separators=(",", ":"))


@dataclass(frozen=True)
class EpisodeKey:
    """What identifies an episode in a campaign and in the store."""

    scenario: str
    params: str  # canonical JSON
    stack: str
    planner: str
    seed: int

    def params_dict(self) -> dict[str, float]:
        return json.loads(self.params)


@dataclass(frozen=True)
class Row:
    key: EpisodeKey
    status: str
    error: str | None
    result: dict[str, Any] | None


def strict_json(value: Any) -> Any:
    """``value`` with every non-finite float replaced by None (JSON ``null``), numpy scalars
    as Python numbers; dicts, lists and tuples recursively."""
    if hasattr(value, "item") and not isinstance(value, (dict, list, tuple)):
        value = value.item()  # numpy scalar
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: strict_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [strict_json(v) for v in value]
    return value


def _encode(result: dict[str, Any]) -> str:
    return json.dumps(strict_json(result), allow_nan=False)


def _inspect(path: FsPath, db: sqlite3.Connection) -> int:
    """Raise StoreError unless ``db`` is a saferad store; returns its episode count."""
    tables = {r[0] for r in db.execute("SELECT name FROM sqlite_master WHERE type='table'")}
    if not {"meta", "episodes"} <= tables:
        raise StoreError(f"{path} is an SQLite database but not a saferad results store "
                         f"(its tables: {', '.join(sorted(tables)) or 'none'})")
    meta_cols = [r[1] for r in db.execute("PRAGMA table_info(meta)")]
    ep_cols = tuple(r[1] for r in db.execute("PRAGMA table_info(episodes)"))
    if meta_cols != ["key", "value"] or ep_cols != EPISODE_COLUMNS:
        raise StoreError(f"{path} is not a saferad results store (its meta/episodes tables "
                         "have other columns)")
    meta = dict(db.execute("SELECT key, value FROM meta"))
    if "schema_version" not in meta:
        raise StoreError(f"{path} is not a saferad results store (its meta table has no "
                         "schema_version)")
    if meta.get("format", FORMAT) != FORMAT:
        raise StoreError(f"{path} is not a saferad results store (meta.format is "
                         f"{meta['format']!r})")
    if meta["schema_version"] != str(SCHEMA_VERSION):
        raise StoreError(f"{path} has schema version {meta['schema_version']}, this saferad "
                         f"reads version {SCHEMA_VERSION}")
    return int(db.execute("SELECT COUNT(*) FROM episodes").fetchone()[0])


def _ro_uri(path: FsPath) -> str:
    """A read-only URI for ``path``: without a ``-wal`` file no writer is active, and
    ``immutable=1`` reads with no lock and creates no ``-shm``/``-wal`` files; with one,
    ``mode=ro`` shares the live writer's WAL."""
    live = FsPath(f"{path}-wal").exists()
    return f"{path.resolve().as_uri()}?{'mode=ro' if live else 'immutable=1'}"


class ResultStore:
    """An open results database: created on first use unless ``readonly``.

    ``readonly=True`` requires an existing store and never writes to it. A writer holds
    the store's lock until :meth:`close`.
    """

    def __init__(self, path: str | os.PathLike[str], *, readonly: bool = False) -> None:
        self.path = FsPath(path)
        self.readonly = readonly
        self._lock_fd: int | None = None
        if self.path.is_dir():
            raise StoreError(f"results store {self.path} is a directory, not a file")
        try:
            self._db = self._open_readonly() if readonly else self._open_writer()
        except sqlite3.DatabaseError as exc:
            self._release()
            raise StoreError(f"{self.path} is damaged or not a saferad results store: "
                             f"{exc}") from None
        except BaseException:
            self._release()
            raise

    # -- opening --------------------------------------------------------------------------
    def _open_readonly(self) -> sqlite3.Connection:
        if not self.path.exists():
            raise StoreError(f"results store {self.path} does not exist")
        db = sqlite3.connect(_ro_uri(self.path), uri=True, timeout=30.0,
                             isolation_level=None)
        try:
            _inspect(self.path, db)
        except BaseException:
            db.close()
            raise
        return db

    def _open_writer(self) -> sqlite3.Connection:
        parent = self.path.parent
        if parent.exists() and not parent.is_dir():
            raise StoreError(f"cannot create results store {self.path}: {parent} is a file, "
                             "not a folder")
        for p in parent.parents:  # a file anywhere above the folder
            if p.exists():
                if not p.is_dir():
                    raise StoreError(f"cannot create results store {self.path}: {p} is a "
                                     "file, not a folder")
                break
        existed = self.path.exists() and self.path.stat().st_size > 0
        if existed:  # inspect read-only first: a foreign database is never modified
            probe = sqlite3.connect(_ro_uri(self.path), uri=True)
            try:
                _inspect(self.path, probe)
            finally:
                probe.close()
        try:
            parent.mkdir(parents=True, exist_ok=True)
            # the lock lives in a side file: a second descriptor on the database itself
            # would drop SQLite's POSIX locks when closed
            self._lock_fd = os.open(lock_path(self.path), os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise StoreError(f"cannot write results store {self.path}: "
                             f"{exc.strerror or exc}") from None
        try:
            fcntl.flock(self._lock_fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            if exc.errno not in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                raise
            self._release()
            raise StoreBusy(f"results store {self.path} is in use by another saferad "
                            "campaign run; wait for it to finish (or give another --out)") \
                from None
        try:
            db = sqlite3.connect(self.path, timeout=30.0, isolation_level=None)
        except sqlite3.OperationalError as exc:
            raise StoreError(f"cannot write results store {self.path}: {exc}") from None
        try:
            db.execute("PRAGMA journal_mode=WAL")
            db.execute("PRAGMA synchronous=NORMAL")
            if not existed:
                db.executescript(SCHEMA)
                db.executemany("INSERT OR IGNORE INTO meta VALUES (?, ?)", [
                    ("schema_version", str(SCHEMA_VERSION)), ("format", FORMAT),
                    ("created_at", iso_now())])
            else:
                _inspect(self.path, db)
                db.execute("INSERT OR IGNORE INTO meta VALUES ('format', ?)", (FORMAT,))
        except sqlite3.OperationalError as exc:
            db.close()
            raise StoreError(f"cannot write results store {self.path}: {exc}") from None
        except BaseException:
            db.close()
            raise
        return db

    def _release(self) -> None:
        if self._lock_fd is not None:
            os.close(self._lock_fd)
            self._lock_fd = None

    def close(self) -> None:
        self._db.close()
        self._release()

    def __enter__(self) -> ResultStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- meta -------------------------------------------------------------------------------
    def meta(self) -> dict[str, str]:
        return dict(self._db.execute("SELECT key, value FROM meta"))

    def meta_json(self, key: str, default: Any) -> Any:
        value = self.meta().get(key)
        return default if value is None else json.loads(value)

    def set_meta(self, key: str, value: Any) -> None:
        text = value if isinstance(value, str) else json.dumps(value, sort_keys=True)
        self._db.execute("INSERT OR REPLACE INTO meta VALUES (?, ?)", (key, text))

    # -- episodes ---------------------------------------------------------------------------
    def done_keys(self) -> set[EpisodeKey]:
        rows = self._db.execute(
            "SELECT scenario, params, stack, planner, seed FROM episodes")
        return {EpisodeKey(*r) for r in rows}

    def failed_keys(self) -> set[EpisodeKey]:
        rows = self._db.execute("SELECT scenario, params, stack, planner, seed FROM episodes "
                                "WHERE status = 'failed'")
        return {EpisodeKey(*r) for r in rows}

    def record(self, key: EpisodeKey, status: str, *, result: dict[str, Any] | None = None,
               error: str | None = None, replace: bool = False) -> bool:
        """Write one episode in its own transaction; False if the key was already stored
        (unless ``replace``, used to retry a failed episode)."""
        if self.readonly:
            raise StoreError(f"results store {self.path} is open read-only")
        verb = "INSERT OR REPLACE" if replace else "INSERT OR IGNORE"
        cur = self._db.execute(
            f"{verb} INTO episodes (scenario, params, stack, planner, seed, status, error, "
            "result, finished_at) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
            (key.scenario, key.params, key.stack, key.planner, key.seed, status, error,
             _encode(result) if result is not None else None, time.time()))
        return cur.rowcount > 0

    def rows(self) -> Iterator[Row]:
        cur = self._db.execute("SELECT scenario, params, stack, planner, seed, status, error, "
                               "result FROM episodes ORDER BY scenario, params, stack, "
                               "planner, seed")
        for *k, status, error, result in cur:
            yield Row(EpisodeKey(*k), status, error,
                      json.loads(result) if result is not None else None)

    def count(self) -> int:
        return int(self._db.execute("SELECT COUNT(*) FROM episodes").fetchone()[0])

    def mean_wall_time(self) -> float | None:
        """Mean ``wall_time_s`` of the stored ok episodes (for ETAs), None if none."""
        row = self._db.execute("SELECT AVG(json_extract(result, '$.wall_time_s')) FROM "
                               "episodes WHERE status = 'ok'").fetchone()
        return None if row[0] is None else float(row[0])


def lock_path(path: str | os.PathLike[str]) -> FsPath:
    """The writer's lock file of the store at ``path``."""
    return FsPath(f"{os.fspath(path)}-lock")


def iso_now() -> str:
    """Now as ISO 8601 UTC, seconds."""
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
