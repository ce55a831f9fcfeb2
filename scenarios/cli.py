"""The ``saferad`` command line: one sub-command per module in :mod:`scenarios.commands`.

Each command module defines ``add_arguments(parser)`` and ``run(args) -> int``; its one-line
help sits in :data:`HELP` here, and the module is imported only when its command runs, so
``saferad --help`` stays fast. Errors a user can fix (TypeError and ValueError alike, missing
or unwritable files: any OSError) become one line on stderr and exit code 2; set
``SAFERAD_DEBUG=1`` for the traceback. Ctrl-C outside a campaign run exits 130.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sqlite3
import sys

#: command name -> module under scenarios.commands
COMMANDS: dict[str, str] = {
    "demo": "demo",
    "render": "render",
    "campaign": "campaign",
    "episode": "episode",
    "scenarios": "scenarios",
    "replay": "replay",
    "compare": "compare",
    "export-radarscenes": "export_radarscenes",
}

#: one-line help per command, kept here so --help needs no imports
HELP: dict[str, str] = {
    "demo": "run the main job on embedded defaults and write a report with plots",
    "render": "bird's-eye GIF of one closed-loop episode per perception stack",
    "campaign": "run a campaign into a results store; export or report it",
    "episode": "re-run a stored episode bit for bit; its animation and time series",
    "scenarios": "list the scenario catalogue with parameters and ranges",
    "replay": "replay RadarScenes-format sequences: reachability ground truth, the paper's tables",
    "compare": "compare two RadarScenes-format data sets: detection statistics side by side",
    "export-radarscenes": "write simulated sequences of a lively parking lot, RadarScenes layout",
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="saferad", description="SAFERad closed-loop testbed for radar perception in parking")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMANDS:
        sub.add_parser(name, help=HELP.get(name, ""), add_help=False)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    if not argv or argv[0] in ("-h", "--help") or argv[0] not in COMMANDS:
        parser.parse_args(argv)  # prints help or the error, exits
        return 2
    name = argv[0]
    module = importlib.import_module(f"scenarios.commands.{COMMANDS[name]}")
    cmd_parser = argparse.ArgumentParser(prog=f"saferad {name}", description=HELP.get(name))
    module.add_arguments(cmd_parser)
    args = cmd_parser.parse_args(argv[1:])
    args.command_line = ["saferad", *argv]  # as typed, for the store's provenance
    try:
        return int(module.run(args) or 0)
    except BrokenPipeError:  # output piped into head & co.
        sys.stderr.close()
        return 0
    except KeyboardInterrupt:
        print(f"saferad {name}: interrupted", file=sys.stderr)
        return 130
    except (TypeError, ValueError, OSError, RuntimeError, sqlite3.Error) as exc:
        if os.environ.get("SAFERAD_DEBUG"):
            raise
        text = one_line(exc)
        if isinstance(exc, sqlite3.Error):  # e.g. a page of the store damaged mid-file
            text = f"the results store is damaged or unreadable: {text}"
        print(f"saferad {name}: error: {text}", file=sys.stderr)
        return 2


def one_line(exc: BaseException) -> str:
    """The message of ``exc`` on one line (an OSError as ``file: reason``)."""
    if isinstance(exc, OSError) and exc.strerror:
        text = f"{exc.filename}: {exc.strerror}" if exc.filename else exc.strerror
    else:
        text = str(exc) or type(exc).__name__
    return " ".join(line.strip() for line in text.splitlines() if line.strip())


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
