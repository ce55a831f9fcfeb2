"""The ``saferad`` command line: dispatch, errors as one line with exit code 2, the demo."""

from __future__ import annotations

import matplotlib.image as mpimg
import numpy as np
import pytest

from scenarios.cli import COMMANDS, HELP, main


def test_every_command_has_help_and_a_module():
    import importlib

    for name, module in COMMANDS.items():
        assert HELP.get(name), f"command {name} has no help line"
        mod = importlib.import_module(f"scenarios.commands.{module}")
        assert callable(mod.add_arguments) and callable(mod.run)


def test_unknown_command_exits_2(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["frobnicate"])
    assert exc.value.code == 2
    assert "invalid choice" in capsys.readouterr().err


def test_user_error_is_one_line_exit_2(tmp_path, capsys):
    assert main(["demo", "--out", str(tmp_path), "--cycles", "0"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == "saferad demo: error: --cycles must be >= 1, got 0"


def test_demo_runs_a_campaign_and_writes_the_report(tmp_path):
    small = tmp_path / "small.toml"
    small.write_text('seeds = 1\nstacks = ["saferad@-10", "blind"]\n'
                     '[[scenario]]\nname = "cpra_m"\n')
    out = tmp_path / "out"
    assert main(["demo", "--out", str(out), "--campaign", str(small), "--workers", "1",
                 "--cycles", "40", "--drilldowns", "0"]) == 0
    report = (out / "report.md").read_text()
    page = (out / "index.html").read_text()
    assert 'id="outcomes"' in page and 'href="pipeline_birdseye.png"' in page
    assert "[index.html](index.html)" in report
    assert "| `saferad@-10` | 1 |" in report and "| `blind` | 1 |" in report
    for png in ("contact_rate.png", "impact_speed.png", "sets.png", "pipeline_birdseye.png"):
        img = mpimg.imread(out / png)
        assert img.shape[0] > 200 and np.std(img[..., :3]) > 0.02, png
    summary = (out / "pipeline_summary.txt").read_text()
    assert "conventional (no regions)" in summary and "B not clustered:" in summary
    # a second run resumes: nothing left to run
    assert main(["demo", "--out", str(out), "--campaign", str(small), "--workers", "1",
                 "--drilldowns", "0"]) == 0


def test_render_writes_one_gif_per_stack(tmp_path):
    from PIL import Image

    code = main(["render", "cpra_s", "--stacks", "oracle,blind", "--every", "6",
                 "--out", str(tmp_path)])
    assert code == 0
    gifs = sorted(p.name for p in tmp_path.glob("*.gif"))
    assert gifs == ["cpra_s_blind_seed0.gif", "cpra_s_oracle_seed0.gif"]
    with Image.open(tmp_path / gifs[0]) as im:
        assert im.n_frames > 3 and im.size[0] > 400


def test_render_rejects_bad_params(tmp_path, capsys):
    assert main(["render", "cpna", "--param", "overlap=2", "--out", str(tmp_path)]) == 2
    assert "outside [0.1, 0.9]" in capsys.readouterr().err


def test_importing_the_episode_loop_does_not_import_scipy_stats():
    import subprocess
    import sys

    code = "import sys, scenarios.episode; print('scipy.stats' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"  # lazy: ~0.5-2 s of import time saved per worker
