"""Write docs/reference/cli.md: every command's ``--help``, as its own parser prints it.

Run from the repository's root (``python docs/gen_reference.py``); the docs test
regenerates the page and fails when the committed one differs, so a flag added or renamed
in code cannot leave the reference behind.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "reference" / "cli.md"

HEADER = """# Command-line reference

Every command's options, as its own `--help` prints them (this page is generated from the
parsers by `python docs/gen_reference.py`; the tests fail when it falls behind the code).
The guides say what the commands are for: training and comparing agents in
[agents.md](../agents.md), calibrating a rig in [calibration.md](../calibration.md), its
free run in [free_run.md](../free_run.md), the maps in [stability_map.md](../stability_map.md).
"""


def parsers() -> list[tuple[str, argparse.ArgumentParser]]:
    """Every shipped command's parser, as ``(command, parser)``, in the order the page lists them."""
    sys.path.insert(0, str(ROOT))  # train.py is a script at the root
    import train
    from agents import compare, curves, evaluate, sweep
    from drill_env.cli import make_parser

    out: list[tuple[str, argparse.ArgumentParser]] = [("python train.py", train.make_parser())]
    out += [
        (f"python -m agents.{m.__name__.split('.')[-1]}", m.make_parser()) for m in (compare, evaluate, curves, sweep)
    ]
    top = make_parser()
    out.append(("python -m drill_env", top))
    sub = next(a for a in top._actions if isinstance(a, argparse._SubParsersAction))
    out += [(f"python -m drill_env {name}", p) for name, p in sub.choices.items()]
    return out


def page() -> str:
    """The reference page's text."""
    os.environ["COLUMNS"] = "100"  # argparse wraps at the terminal's width: one width for everyone
    parts = [HEADER]
    for command, parser in parsers():
        parts.append(f"## `{command}`\n\n```text\n{parser.format_help().rstrip()}\n```\n")
    return "\n".join(parts)


def main() -> int:
    """Write the page atomically."""
    from drill_env.io import atomic_write_text

    atomic_write_text(PAGE, page())
    print(f"wrote {PAGE.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
