"""Files written so that nothing is ever half-written (a temporary file, then a rename), and read with a check."""

from __future__ import annotations

import functools
import os
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

__all__ = [
    "INTERRUPTED",
    "atomic_write_text",
    "check_csv_has_rows",
    "command_provenance",
    "interruptible",
    "jsonable",
    "provenance",
    "source_commit",
]

INTERRUPTED = 130
"""Exit status of a command stopped by Ctrl-C (128 + SIGINT, as shells report it)."""


def interruptible(prog: str) -> Callable[[Callable[..., int]], Callable[..., int]]:
    """Wrap a command's ``main``: Ctrl-C prints one line and exits :data:`INTERRUPTED`, no traceback.

    Every file the package writes goes through :func:`atomic_write_text` (or a temporary
    file and a rename), so an interrupted command leaves each output whole or absent.
    """

    def wrap(main: Callable[..., int]) -> Callable[..., int]:
        @functools.wraps(main)
        def run(*args: Any, **kwargs: Any) -> int:
            try:
                return main(*args, **kwargs)
            except KeyboardInterrupt:
                print(f"{prog}: interrupted; no file is half-written (each output is whole or absent)", file=sys.stderr)
                return INTERRUPTED

        return run

    return wrap


def check_csv_has_rows(path: str | os.PathLike[str], rows: str = "data rows") -> None:
    """Refuse, in one line naming the file, a CSV (optionally gzipped) that is empty or holds a header only."""
    import gzip

    path = Path(path)
    opener = gzip.open if path.suffix.lower() == ".gz" else open
    try:
        with opener(path, "rt", encoding="utf-8") as fh:
            lines = [line for _, line in zip(range(2), (x for x in fh if x.strip()))]
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path}: cannot read as CSV ({exc})") from None
    if not lines:
        raise ValueError(f"{path}: the file is empty: expected a header row and {rows}")
    if len(lines) < 2:
        raise ValueError(f"{path}: a header row but no {rows}")


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file and a rename (never half-written)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        os.chmod(tmp, 0o644)  # mkstemp makes 0600; results and packaged data are for everyone
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def jsonable(obj: Any) -> Any:
    """``obj`` as plain JSON types: numpy scalars and arrays converted, every non-finite float as None.

    ``json.dumps(jsonable(x), allow_nan=False)`` then writes valid JSON (no ``NaN`` or ``Infinity``).
    """
    import math

    import numpy as np

    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (np.floating, float)):
        return float(obj) if math.isfinite(float(obj)) else None
    if isinstance(obj, np.integer):
        return int(obj)
    return obj


def source_commit() -> str | None:
    """The git commit the package runs from, ``+changes`` appended if its files differ from it; ``None`` outside git.

    A wheel install has no repository around it, so its result files say ``None`` and
    rely on the version.
    """
    import subprocess

    root = Path(__file__).resolve().parent
    try:
        head, top = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "HEAD", "--show-toplevel"],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.splitlines()
        # the package's and the agents' sources: a result measured with uncommitted code says so
        dirty = subprocess.run(
            ["git", "-C", top, "status", "--porcelain", "--", "drill_env", "agents", "train.py", "configs"],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError, ValueError):  # no git, no repository, or not two lines
        return None
    return head + ("+changes" if dirty else "")


def provenance(command: str) -> dict[str, Any]:
    """Where a result file comes from: the command that wrote it, the package's version and :func:`source_commit`."""
    from drill_env.version import __version__

    return {"command": command, "version": __version__, "commit": source_commit()}


def command_provenance(program: str, argv: list[str] | None = None) -> dict[str, Any]:
    """:func:`provenance` of ``program`` run with ``argv`` (``sys.argv[1:]`` when ``None``: the command as typed)."""
    import sys

    return provenance(" ".join([program, *(sys.argv[1:] if argv is None else argv)]))
