"""Campaigns: scenario grids x stacks x planners x seeds, run in parallel into the store.

A campaign file is TOML::

    seeds = 5                      # a count (seeds 0..4) or a list [0, 3, 7]
    stacks = ["rcs@-10", "saferad@-10", "oracle", "blind"]
    planners = ["track", "brake"]  # optional, default ["track"]

    [[scenario]]
    name = "cpna"
    ego_speed = [10, 20, 30]       # a list: one value of a grid axis
    overlap = 0.25                 # a single value

Unknown keys, unknown scenarios or parameters, values outside their ranges, seeds outside
[0, 2**63 - 1], more than :data:`MAX_EPISODES` episodes (counted before the grid is
built): errors, never silently ignored. Episodes run through any ``concurrent.futures.Executor``
(:mod:`saferad.parallel`: a local process pool, spawn, one BLAS/OpenMP thread per worker;
or Dask). Every episode depends only on its
key, so results never depend on worker count or completion order.
"""

from __future__ import annotations

import itertools
import math
import threading
import tomllib
import traceback
from collections.abc import Iterable
from concurrent.futures import FIRST_COMPLETED, BrokenExecutor, Executor, Future, wait
from dataclasses import dataclass
from pathlib import Path as FsPath
from typing import Any

from tqdm import tqdm

from scenarios.catalogue import build_scenario, get_scenario, resolve_params
from scenarios.stacks import canonical_planner, parse_stack
from scenarios.store import EpisodeKey, ResultStore, canonical_params

TOP_KEYS = {"seeds", "stacks", "planners", "scenario"}
#: seeds are SQLite integers: 0 <= seed < 2**63
MAX_SEED = 2**63 - 1
#: a campaign larger than this is refused before anything is built (about 6 days of work
#: on 2 cores at 1 s per episode): split it into several files
MAX_EPISODES = 1_000_000


class CampaignInterrupted(Exception):
    """``run_campaign`` stopped by its ``stop`` event; ``counts`` as returned normally,
    plus ``cancelled`` (episodes not run)."""

    def __init__(self, counts: dict[str, int]) -> None:
        super().__init__(f"interrupted after {counts['ran']} episodes")
        self.counts = counts


@dataclass(frozen=True)
class Campaign:
    """A parsed campaign: the scenario parameter sets, stacks, planners and seeds."""

    scenarios: tuple[tuple[str, dict[str, float]], ...]
    stacks: tuple[str, ...]
    planners: tuple[str, ...]
    seeds: tuple[int, ...]

    def episodes(self) -> list[EpisodeKey]:
        """Every episode, in a fixed order."""
        return [EpisodeKey(name, canonical_params(params), stack, planner, seed)
                for (name, params), stack, planner, seed
                in itertools.product(self.scenarios, self.stacks, self.planners, self.seeds)]


def load_campaign(path: str | FsPath) -> Campaign:
    """Read and validate a campaign TOML file."""
    path = FsPath(path)
    if path.is_dir():
        raise ValueError(f"campaign file {path} is a directory, not a TOML file")
    if not path.exists():
        raise FileNotFoundError(f"campaign file {path} does not exist")
    raw = path.read_bytes()
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ValueError(f"campaign file {path} is not UTF-8 text (byte 0x{raw[exc.start]:02x} "
                         f"at offset {exc.start})") from None
    try:
        data = tomllib.loads(text)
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
        n_seeds = seeds
    else:
        n_seeds = len(seeds)
        bad = [s for s in seeds if isinstance(s, bool) or not isinstance(s, int)
               or not 0 <= s <= MAX_SEED]
        if not seeds or bad:
            raise ValueError(f"{where}: seeds must be integers in [0, 2**63 - 1], got "
                             f"{bad[0] if bad else seeds!r}")
        if len(set(seeds)) != len(seeds):
            raise ValueError(f"{where}: seeds has duplicates: {seeds}")
    stacks = data.get("stacks")
    if not isinstance(stacks, list) or not stacks:
        raise ValueError(f"{where}: stacks must be a non-empty list, e.g. ['saferad@-10']")
    stacks = [parse_stack(s).name for s in stacks]
    planners = data.get("planners", ["track"])
    if not isinstance(planners, list) or not planners:
        raise ValueError(f"{where}: planners must be a non-empty list")
    # one spelling per planner, as for stacks: " brake", "brake" and "brake@1/1" are one
    planners = [canonical_planner(p) for p in planners]
    tables = data.get("scenario")
    if not isinstance(tables, list) or not tables:
        raise ValueError(f"{where}: needs at least one [[scenario]] table")
    # the episode count first, from the sizes alone: nothing is built for a huge campaign
    n_grid = sum(math.prod(len(v) if isinstance(v, list) else 1
                           for k, v in t.items() if k != "name")
                 for t in tables if isinstance(t, dict))
    n_episodes = n_grid * len(set(stacks)) * len(set(planners)) * n_seeds
    if n_episodes > MAX_EPISODES:
        raise ValueError(f"{where}: {n_episodes:,} episodes ({n_grid:,} scenario parameter "
                         f"sets x {len(set(stacks))} stacks x {len(set(planners))} planners x "
                         f"{n_seeds:,} seeds) exceed the limit of {MAX_EPISODES:,}: split "
                         "the campaign")
    if isinstance(seeds, int):
        seeds = list(range(seeds))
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
    seen: set[tuple[str, str]] = set()
    for n, p in grid:
        if (n, canonical_params(p)) in seen:
            raise ValueError(f"{where}: scenario {n} with {canonical_params(p)} appears twice")
        seen.add((n, canonical_params(p)))
    return Campaign(tuple(grid), tuple(dict.fromkeys(stacks)), tuple(dict.fromkeys(planners)),
                    tuple(seeds))


# -- running --------------------------------------------------------------------------------
def run_key(key: EpisodeKey) -> tuple[EpisodeKey, str, dict[str, Any] | None, str | None]:
    """Run one episode in a worker; an exception becomes a 'failed' record, not a crash."""
    from scenarios.episode import run_episode

    try:
        r = run_episode(key.scenario, key.stack, key.planner, key.seed,
                        params=key.params_dict())
        return key, "ok", r.summary(), None
    except Exception:  # noqa: BLE001 - any failure of one episode is data, not a crash
        return key, "failed", None, traceback.format_exc(limit=20)


def _stop_executor(executor: Executor) -> None:
    """Cancel queued work and stop the running episodes now (they are lost: unfinished)."""
    terminate = getattr(executor, "terminate", None)
    if callable(terminate):  # saferad.parallel.LocalPool
        terminate()
        return
    try:
        executor.shutdown(wait=False, cancel_futures=True)
    except TypeError:  # an executor without cancel_futures
        executor.shutdown(wait=False)


def run_campaign(campaign: Campaign, store: ResultStore, executor: Executor, *,
                 retry_failed: bool = False, progress: bool = True,
                 stop: threading.Event | None = None) -> dict[str, int]:
    """Run every episode of ``campaign`` not yet in ``store``; record each as it finishes.

    Returns counts: ``total``, ``skipped`` (already stored), ``ran``, ``failed``. When
    ``stop`` is set (a signal handler sets it), queued episodes are cancelled, the running
    ones stopped (with :meth:`saferad.parallel.LocalPool.terminate`), every finished one
    is recorded, and :class:`CampaignInterrupted` is raised within a fraction of a second.
    """
    keys = campaign.episodes()
    done = store.done_keys()
    if retry_failed:
        done -= store.failed_keys()
    todo = [k for k in keys if k not in done]
    counts = {"total": len(keys), "skipped": len(keys) - len(todo), "ran": 0, "failed": 0}
    bar = tqdm(total=len(keys), initial=counts["skipped"], unit="ep", disable=not progress,
               desc="episodes", smoothing=0.1, mininterval=0.5)

    def finish(fut: Future) -> None:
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

    futures: dict[Future, EpisodeKey] = {}
    try:
        for k in todo:
            if stop is not None and stop.is_set():
                break
            futures[executor.submit(run_key, k)] = k
        pending = set(futures)
        while pending and not (stop is not None and stop.is_set()):
            finished, pending = wait(pending, timeout=0.2, return_when=FIRST_COMPLETED)
            for fut in finished:
                if stop is not None and stop.is_set():  # Ctrl-C may have hit a worker too
                    pending |= {fut}
                    continue
                finish(fut)
        if stop is not None and stop.is_set():
            _stop_executor(executor)
            for fut in pending:  # finished between the last wait and the stop: keep them
                if fut.done() and not fut.cancelled() and fut.exception() is None:
                    finish(fut)
            counts["cancelled"] = len(todo) - counts["ran"]
            raise CampaignInterrupted(counts)
    finally:
        bar.close()
    return counts


def iter_results(store: ResultStore) -> Iterable[dict[str, Any]]:
    """One flat dict per stored episode (for export and the report)."""
    for row in store.rows():
        out = {"scenario": row.key.scenario, "params": row.key.params, "stack": row.key.stack,
               "planner": row.key.planner, "seed": row.key.seed, "status": row.status,
               "error": row.error}
        if row.result is not None:  # a null metric is a NaN (strict JSON); set_counts stays
            out.update({k: (math.nan if v is None and k != "set_counts" else v)
                        for k, v in row.result.items()
                        if k not in ("scenario", "params", "stack", "planner", "seed")})
        yield out
