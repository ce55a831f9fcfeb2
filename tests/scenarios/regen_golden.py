"""Rewrite ``tests/data/golden_episodes.json`` from the current code (see
``tests/scenarios/test_golden.py``). Run from the repository root::

    PYTHONPATH=$PWD python -m tests.scenarios.regen_golden
"""

from __future__ import annotations

import json

import scenarios  # noqa: F401, I001  (first: caps numpy's CPU dispatch before numpy loads, as tests/conftest.py)
from tests.scenarios.test_golden import CASES, GOLDEN, _key, run_case


def main() -> None:
    data = {_key(*c): run_case(*c) for c in CASES}
    GOLDEN.write_text(json.dumps(data, indent=1, sort_keys=True) + "\n")
    print(f"wrote {len(data)} episodes to {GOLDEN}")


if __name__ == "__main__":
    main()
