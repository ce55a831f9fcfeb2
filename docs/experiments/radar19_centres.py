"""radar19: the calibration with dominant vehicle centres (``TargetClass.centres``) set per class.

The switch is a field of the target class, 0 (off) for every class in the code; this
script runs ``python -m sim.calibration`` with the classes named replaced by copies with
the share given, without changing the code's defaults: the calibration's own ``car`` /
``large_vehicle`` object classes (``sim.calibration.CLASSES``) and the lot's parked cars
and vans (``sim.lot``'s ``PARKED_CAR`` / ``VAN``, which the scene rows' lively lots use).
Only for this process; identity tests elsewhere (``sim.priors``) do not run in the
calibration.

    PYTHONPATH=$PWD python docs/experiments/radar19_centres.py \\
        --centres car=0.97 --centres large_vehicle=0.97 [--centres parked_car=0.97 \\
        --centres van=0.97] -- --seeds 0 100 200 300 400
"""

from __future__ import annotations

import argparse
import dataclasses
import sys

import scenarios  # noqa: F401  (before numpy: the project's numpy dispatch cap)
import sim.calibration as cal
import sim.lot as lot
from sim.actors import CAR, LARGE_VEHICLE, PARKED_CAR, VAN

NAMES = {"car": CAR, "large_vehicle": LARGE_VEHICLE, "parked_car": PARKED_CAR, "van": VAN}


def apply(settings: list[str]) -> dict[str, float]:
    """Replace the classes named in ``NAME=SHARE`` settings (``NAMES``) for this process."""
    shares: dict[str, float] = {}
    for item in settings:
        name, sep, value = item.partition("=")
        if not sep or name not in NAMES:
            raise SystemExit(f"--centres wants NAME=SHARE with NAME in {sorted(NAMES)}, "
                             f"got {item!r}")
        shares[name] = float(value)
    for name, share in shares.items():
        kind = dataclasses.replace(NAMES[name], centres=share)
        if name == "car":
            cal.CLASSES["car"] = (kind,) + cal.CLASSES["car"][1:]
        elif name == "large_vehicle":
            cal.CLASSES["large vehicle"] = (kind,) + cal.CLASSES["large vehicle"][1:]
        elif name == "parked_car":
            lot.PARKED_CAR = kind
        else:
            lot.VAN = kind
    return shares


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    own, rest = (argv[:argv.index("--")], argv[argv.index("--") + 1:]) if "--" in argv \
        else (argv, [])
    ap = argparse.ArgumentParser(prog="radar19_centres.py")
    ap.add_argument("--centres", action="append", default=[], metavar="NAME=SHARE")
    shares = apply(ap.parse_args(own).centres)
    print(f"centres: {shares or 'none'}", flush=True)
    return cal.main(rest)


if __name__ == "__main__":
    raise SystemExit(main())
