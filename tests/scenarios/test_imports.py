"""The closed loop imports no more than it runs (issue 15): ``scipy.stats`` (0.5-1.4 s of
import, for calibration and reports only) stays out of ``import scenarios.episode``."""

from __future__ import annotations

import subprocess
import sys


def test_episode_import_does_not_pull_scipy_stats():
    code = ("import sys, scenarios.episode, scenarios.campaign; "
            "print(sorted(m for m in sys.modules if m.startswith(('scipy.stats', 'sklearn'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "[]", out.stdout
