"""The results store: one SQLite row per finished episode, committed as it finishes.

The database runs in WAL mode; each episode is written in its own transaction, keyed
uniquely by ``(scenario, params, stack, planner, seed)`` (``params`` as canonical JSON:
sorted keys, no spaces). A process killed at any moment therefore loses nothing already
reported and can never write an episode twice. ``meta.schema_version`` guards the layout.
"""

from __future__ import annotations

import json
import math
import sqlite3
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path as FsPath
from typing import Any

SCHEMA_VERSION = 1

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
CREATE TABLE IF NOT EXISTS envelopes (
    scenario TEXT NOT NULL,
    params TEXT NOT NULL,
    param TEXT NOT NULL,
    stack TEXT NOT NULL,
    planner TEXT NOT NULL,
    result TEXT NOT NULL,
    finished_at REAL NOT NULL,
    UNIQUE (scenario, params, param, stack, planner)
);
"""


def canonical_params(params: dict[str, Any]) -> str:
    """The key form of a parameter set: JSON with sorted keys and no spaces (numbers as
    floats; categorical values such as ``variant`` or ``variation`` as strings)."""
    return json.dumps({k: v if isinstance(v, str) else float(v) for k, v in params.items()},
                      sort_keys=True, separators=(",", ":"))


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


def _json_default(value: Any) -> Any:
    if hasattr(value, "item"):  # numpy scalars
        return value.item()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def _encode(result: dict[str, Any]) -> str:
    # NaN and inf are kept as JSON's non-standard tokens, which Python reads back
    return json.dumps(result, default=_json_default, allow_nan=True)


class ResultStore:
    """An open results database (created on first use)."""

    def __init__(self, path: str | FsPath) -> None:
        self.path = FsPath(path)
        if self.path.exists() and self.path.is_dir():
            raise ValueError(f"results store {self.path} is a directory")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        try:
            self._db = sqlite3.connect(self.path, timeout=30.0, isolation_level=None)
            self._db.execute("PRAGMA journal_mode=WAL")
            self._db.execute("PRAGMA synchronous=NORMAL")
            self._db.executescript(SCHEMA)
        except sqlite3.DatabaseError as exc:
            raise ValueError(f"{self.path} is not a saferad results store: {exc}") from None
        version = self._db.execute("SELECT value FROM meta WHERE key='schema_version'")
        row = version.fetchone()
        if row is None:
            self._db.execute("INSERT INTO meta VALUES ('schema_version', ?)",
                             (str(SCHEMA_VERSION),))
        elif int(row[0]) != SCHEMA_VERSION:
            raise ValueError(f"{self.path} has schema version {row[0]}, this saferad reads "
                             f"version {SCHEMA_VERSION}")

    def close(self) -> None:
        self._db.close()

    def __enter__(self) -> ResultStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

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

    def record_envelope(self, scenario: str, params: str, param: str, stack: str,
                        planner: str, result: dict[str, Any]) -> None:
        """Store (replace) the avoidance envelope found for one search
        (:mod:`scenarios.envelope`); ``params`` the fixed parameters, canonical JSON."""
        self._db.execute(
            "INSERT OR REPLACE INTO envelopes (scenario, params, param, stack, planner, "
            "result, finished_at) VALUES (?, ?, ?, ?, ?, ?, ?)",
            (scenario, params, param, stack, planner, _encode(result), time.time()))

    def envelopes(self) -> list[dict[str, Any]]:
        """Every stored envelope, one dict each (the result with its search key)."""
        cur = self._db.execute("SELECT scenario, params, param, stack, planner, result "
                               "FROM envelopes ORDER BY scenario, params, param, stack, "
                               "planner")
        return [{**json.loads(res), "scenario": sc, "params": pa, "param": pm,
                 "stack": st, "planner": pl} for sc, pa, pm, st, pl, res in cur]

    def count(self) -> int:
        return int(self._db.execute("SELECT COUNT(*) FROM episodes").fetchone()[0])


def finite_or_none(value: Any) -> Any:
    """For tables: NaN -> None (empty cell); other values unchanged."""
    if isinstance(value, float) and math.isnan(value):
        return None
    return value
