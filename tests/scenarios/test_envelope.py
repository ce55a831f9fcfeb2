"""``saferad campaign envelope``: the bisection, the store, the command line."""

from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor

import pytest

from scenarios.campaign import iter_results
from scenarios.cli import main
from scenarios.envelope import EnvelopeSearch, bisect_envelope, find_envelope, parse_param_range
from scenarios.report import write_report
from scenarios.store import ResultStore


def test_bisection_brackets_the_step_within_tol():
    seen = []

    def passes(v):
        seen.append(v)
        return v <= 17.3

    out = bisect_envelope(passes, 10.0, 30.0, 0.5)
    # 10 ok, 30 fails, then 20 x, 15 ok, 17.5 x, 16.25 ok, 16.875 ok, 17.1875 ok -> 0.3125 wide
    assert seen == [10.0, 30.0, 20.0, 15.0, 17.5, 16.25, 16.875, 17.1875]
    assert out == {"status": "found", "value": 17.1875, "fail_at": 17.5}
    assert bisect_envelope(lambda v: False, 10, 30, 0.5)["status"] == "below"
    above = bisect_envelope(lambda v: True, 10, 30, 0.5)
    assert above["status"] == "above" and above["value"] == 30 and math.isnan(above["fail_at"])


def test_envelope_runs_into_the_store_and_resumes(tmp_path):
    path = tmp_path / "r.sqlite"
    search = EnvelopeSearch("cpra_m", "blind", lo=6.0, hi=8.0, seeds=2, variation="protocol")
    with ResultStore(path) as store, ThreadPoolExecutor(2) as ex:
        out = find_envelope(search, store, ex)
        n = store.count()
        again = find_envelope(search, store, ex)  # resumes: nothing new to run
        assert store.count() == n == 2  # blind never avoids: one probe at the low end
        envs = store.envelopes()
        rows = list(iter_results(store))
    assert out["status"] == again["status"] == "below" and out["fail_at"] == 6.0
    assert [p["avoided"] for p in out["probes"]] == [0]
    assert envs[0]["stack"] == "blind" and envs[0]["param"] == "ego_speed"
    assert '"variation":"protocol"' in envs[0]["params"]
    md = write_report(rows, tmp_path / "rep", envelopes=envs).read_text()
    assert "## Avoidance envelope" in md and "< 6" in md


@pytest.mark.parametrize("argv, match", [
    (["cpna", "--stack", "saferad@-10", "--param", "ego_speed=10"], "NAME=lo:hi"),
    (["cpna", "--stack", "saferad@-10", "--param", "speed=10:20"], "no numeric parameter"),
    (["cpna", "--stack", "saferad@-10", "--param", "ego_speed=10:50"], "outside"),
    (["cpna", "--stack", "saferad@-10", "--param", "ego_speed=20:10"], "lo < hi"),
    (["cpna", "--stack", "radar"], "unknown stack"),
    (["cpna", "--stack", "oracle", "--variation", "wild"], "unknown variation"),
    (["cpna", "--stack", "oracle", "--seeds", "0"], "seeds must be"),
    (["cpra_s", "--stack", "oracle", "--param", "variant=1:2"], "no numeric parameter"),
])
def test_bad_envelope_arguments_are_one_line_errors_and_write_nothing(tmp_path, capsys,
                                                                      argv, match):
    out = tmp_path / "r.sqlite"
    assert main(["campaign", "envelope", *argv, "--planner", "brake", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert match in err and len(err.splitlines()) == 1
    assert not out.exists()


def test_envelope_help_exits_0(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["campaign", "envelope", "--help"])
    assert exc.value.code == 0
    assert "--param NAME=lo:hi" in capsys.readouterr().out
    assert parse_param_range("overlap=0.1:0.9") == ("overlap", 0.1, 0.9)
