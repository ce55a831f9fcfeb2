"""Campaigns: scenario grids x stacks x planners x seeds, run in parallel into the store.

A campaign file is TOML::

    seeds = 5                      # a count (seeds 0..4) or a list [0, 3, 7]
    stacks = ["rcs@-10", "saferad@-10", "oracle", "blind"]
    planners = ["brake"]           # optional, default ["brake"]

    [[scenario]]
    name = "cpna"
    ego_speed = [10, 20, 30]       # a list: one value of a grid axis
    overlap = 0.25                 # a single value

    variation = "protocol"         # optional top-level key: none (default) | protocol |
                                   # naturalistic (what each seed draws; catalogue.variation)

Unknown keys, unknown scenarios or parameters, values outside their ranges: errors, never
silently ignored. Episodes run through any ``concurrent.futures.Executor``
(:mod:`saferad.parallel`: a local process pool, spawn, one BLAS/OpenMP thread per worker;
or Dask). Every episode depends only on its
key, so results never depend on worker count or completion order.
"""

from __future__ import annotations

import itertools
import tomllib
import traceback
from collections.abc import Iterable
from concurrent.futures import BrokenExecutor, Executor, as_completed
from dataclasses import dataclass
from pathlib import Path as FsPath
from typing import Any

from tqdm import tqdm

from scenarios.catalogue import build_scenario, check_variation, get_scenario, resolve_params
from scenarios.stacks import make_planner, parse_stack
from scenarios.store import EpisodeKey, ResultStore, canonical_params

TOP_KEYS = {"seeds", "stacks", "planners", "scenario", "variation"}


@dataclass(frozen=True)
class Campaign:
    """A parsed campaign: the scenario parameter sets, stacks, planners and seeds."""

    scenarios: tuple[tuple[str, dict[str, float]], ...]
    stacks: tuple[str, ...]
    planners: tuple[str, ...]
    seeds: tuple[int, ...]
    variation: str = "none"

    def episodes(self) -> list[EpisodeKey]:
        """Every episode, in a fixed order. A varied trial's key carries ``variation`` in
        its params (nominal keys stay as they were)."""
        extra = {} if self.variation == "none" else {"variation": self.variation}
        return [EpisodeKey(name, canonical_params({**params, **extra}), stack, planner, seed)
                for (name, params), stack, planner, seed
                in itertools.product(self.scenarios, self.stacks, self.planners, self.seeds)]


def load_campaign(path: str | FsPath) -> Campaign:
    """Read and validate a campaign TOML file."""
    path = FsPath(path)
    if not path.is_file():
        raise FileNotFoundError(f"campaign file {path} does not exist")
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{path}: not valid TOML: {exc}") from None
    return parse_campaign(data, str(path))


def parse_campaign(data: dict[str, Any], where: str = "campaign") -> Campaign:
    unknown = sorted(set(data) - TOP_KEYS)
    if unknown:
        raise ValueError(f"{where}: unknown key(s) {unknown}; valid: {sorted(TOP_KEYS)}")
    seeds = data.get("seeds", 1)
    if isinstance(seeds, bool) or not isinstance(seeds, (int, list)):
        raise ValueError(f"{where}: seeds must be a count or a list of integers")
    if isinstance(seeds, int):
        if seeds < 1:
            raise ValueError(f"{where}: seeds must be >= 1, got {seeds}")
        seeds = list(range(seeds))
    if not seeds or any(isinstance(s, bool) or not isinstance(s, int) or s < 0 for s in seeds):
        raise ValueError(f"{where}: seeds must be non-negative integers, got {seeds}")
    if len(set(seeds)) != len(seeds):
        raise ValueError(f"{where}: seeds has duplicates: {seeds}")
    stacks = data.get("stacks")
    if not isinstance(stacks, list) or not stacks:
        raise ValueError(f"{where}: stacks must be a non-empty list, e.g. ['saferad@-10']")
    stacks = [parse_stack(s).name for s in stacks]
    planners = data.get("planners", ["brake"])
    if not isinstance(planners, list) or not planners:
        raise ValueError(f"{where}: planners must be a non-empty list")
    for p in planners:
        _check_planner(p)
    variation = data.get("variation", "none")
    if not isinstance(variation, str):
        raise ValueError(f"{where}: variation must be a string, got {variation!r}")
    try:
        check_variation(variation)
    except ValueError as exc:
        raise ValueError(f"{where}: {exc}") from None
    tables = data.get("scenario")
    if not isinstance(tables, list) or not tables:
        raise ValueError(f"{where}: needs at least one [[scenario]] table")
    grid: list[tuple[str, dict[str, float]]] = []
    for i, table in enumerate(tables):
        if not isinstance(table, dict) or "name" not in table:
            raise ValueError(f"{where}: [[scenario]] #{i + 1} needs a name")
        name = table["name"]
        if not isinstance(name, str):
            raise ValueError(f"{where}: [[scenario]] #{i + 1}: name must be one string, got "
                             f"{name!r} (write one table per scenario)")
        get_scenario(name)
        axes = {k: (v if isinstance(v, list) else [v]) for k, v in table.items() if k != "name"}
        for k, values in axes.items():
            if not values:
                raise ValueError(f"{where}: scenario {name!r} parameter {k} has an empty list")
        keys = list(axes)
        for combo in itertools.product(*(axes[k] for k in keys)):
            params = resolve_params(name, dict(zip(keys, combo, strict=True)))
            build_scenario(name, params)  # cross-parameter checks fail here, not mid-run
            grid.append((name, params))
    for dup in {(n, canonical_params(p)) for n, p in grid if grid.count((n, p)) > 1}:
        raise ValueError(f"{where}: scenario {dup[0]} with {dup[1]} appears twice")
    return Campaign(tuple(grid), tuple(dict.fromkeys(stacks)), tuple(dict.fromkeys(planners)),
                    tuple(seeds), variation)


def _check_planner(name: Any) -> None:
    from agents import PathFollower, Route

    make_planner(name, PathFollower(Route.straight((0, 0), 0.0, 1.0), 1.0))


# -- running --------------------------------------------------------------------------------
def run_key(key: EpisodeKey) -> tuple[EpisodeKey, str, dict[str, Any] | None, str | None]:
    """Run one episode in a worker; an exception becomes a 'failed' record, not a crash."""
    from scenarios.episode import run_episode

    try:
        params = key.params_dict()
        variation = params.pop("variation", "none")
        r = run_episode(key.scenario, key.stack, key.planner, key.seed, params=params,
                        variation=variation)
        return key, "ok", r.summary(), None
    except Exception:  # noqa: BLE001 - any failure of one episode is data, not a crash
        return key, "failed", None, traceback.format_exc(limit=20)


def run_campaign(campaign: Campaign, store: ResultStore, executor: Executor, *,
                 retry_failed: bool = False, progress: bool = True) -> dict[str, int]:
    """Run every episode of ``campaign`` not yet in ``store``; record each as it finishes.

    Returns counts: ``total``, ``skipped`` (already stored), ``ran``, ``failed``.
    """
    keys = campaign.episodes()
    done = store.done_keys()
    if retry_failed:
        done -= store.failed_keys()
    todo = [k for k in keys if k not in done]
    counts = {"total": len(keys), "skipped": len(keys) - len(todo), "ran": 0, "failed": 0}
    bar = tqdm(total=len(keys), initial=counts["skipped"], unit="ep", disable=not progress,
               desc="episodes", smoothing=0.1, mininterval=0.5)
    try:
        futures = {executor.submit(run_key, k): k for k in todo}
        for fut in as_completed(futures):
            try:
                key, status, result, error = fut.result()
            except BrokenExecutor as exc:
                # a worker process died (killed, out of memory): which episode did it is
                # unknown, so the unfinished ones stay missing and a re-run resumes them
                missing = len(todo) - counts["ran"]
                raise RuntimeError(f"a worker process died ({exc!r}); {missing} episodes "
                                   "were not recorded: run the command again to resume") \
                    from None
            except Exception as exc:  # noqa: BLE001 - e.g. a distributed worker lost
                key, status, result = futures[fut], "failed", None
                error = f"the executor failed to run the episode: {exc!r}"
            store.record(key, status, result=result, error=error, replace=retry_failed)
            counts["ran"] += 1
            counts["failed"] += status == "failed"
            bar.update(1)
    finally:
        bar.close()
    return counts


def iter_results(store: ResultStore) -> Iterable[dict[str, Any]]:
    """One flat dict per stored episode (for export and the report)."""
    for row in store.rows():
        out = {"scenario": row.key.scenario, "params": row.key.params, "stack": row.key.stack,
               "planner": row.key.planner, "seed": row.key.seed, "status": row.status,
               "error": row.error}
        if row.result is not None:
            out.update({k: v for k, v in row.result.items()
                        if k not in ("scenario", "params", "stack", "planner", "seed")})
        yield out
