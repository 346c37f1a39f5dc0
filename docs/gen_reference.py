"""Write docs/reference/cli.md and cli_agents.md: every command's ``--help``, as its own parser prints it.

Two pages: the simulator's commands (``python -m drill_env ...``) and the agents' (``train.py``,
``agents.*``), each within the docs' page length. Run from the repository's root
(``python docs/gen_reference.py``); the docs test regenerates the pages and fails when a
committed one differs, so a flag added or renamed in code cannot leave the reference behind.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "reference" / "cli.md"
AGENTS_PAGE = ROOT / "docs" / "reference" / "cli_agents.md"

HEADER = """# Command-line reference: the simulator

Every `python -m drill_env` command's options, as its own `--help` prints them (this page is
generated from the parsers by `python docs/gen_reference.py`; the tests fail when it falls
behind the code). Training and comparing agents (`train.py`, `agents.*`):
[cli_agents.md](cli_agents.md). The guides say what the commands are for: calibrating a rig
in [calibration.md](../calibration.md), its free run in [free_run.md](../free_run.md), the
maps in [stability_map.md](../stability_map.md).
"""

AGENTS_HEADER = """# Command-line reference: the agents

Every agents' command's options, as its own `--help` prints them (generated as
[cli.md](cli.md), the simulator's commands, is). The guide says what they are for: training,
evaluating and comparing agents in [agents.md](../agents.md).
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


def _page(header: str, commands: list[tuple[str, argparse.ArgumentParser]]) -> str:
    os.environ["COLUMNS"] = "100"  # argparse wraps at the terminal's width: one width for everyone
    parts = [header]
    for command, parser in commands:
        parts.append(f"## `{command}`\n\n```text\n{parser.format_help().rstrip()}\n```\n")
    return "\n".join(parts)


def pages() -> dict[Path, str]:
    """The reference pages' texts: the simulator's commands, and the agents'."""
    every = parsers()
    simulator = [(c, p) for c, p in every if c.startswith("python -m drill_env")]
    agents = [(c, p) for c, p in every if not c.startswith("python -m drill_env")]
    return {PAGE: _page(HEADER, simulator), AGENTS_PAGE: _page(AGENTS_HEADER, agents)}


def main() -> int:
    """Write the pages atomically."""
    from drill_env.io import atomic_write_text

    for path, text in pages().items():
        atomic_write_text(path, text)
        print(f"wrote {path.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
