"""The one argument-parsing module: helpers every command line uses (``drill-env``, ``train.py``, ``agents``)."""

from __future__ import annotations

import argparse
import sys
from typing import Any, Callable

from drill_env.errors import ParameterError

__all__ = ["DeprecatedFlag", "error_text", "parse_assignments", "split_assignment"]


def error_text(exc: Exception, aliases: dict[str, str] | None = None) -> str:
    """The line a command line prints for ``exc``: a :class:`ParameterError` names its flag, not the parameter.

    ``aliases``: the flag of a parameter whose flag is not ``--`` and its name with dashes.
    """
    return exc.for_flag(aliases) if isinstance(exc, ParameterError) else str(exc)


def split_assignment(item: str, flag: str, sep: str = "=", example: str = "", label: str = "NAME") -> tuple[str, str]:
    """``NAME<sep>VALUE`` as ``(name, value text)``, stripped: the one parser of every assignment flag.

    ``--set`` and ``--hold`` write ``NAME=VALUE``; ``--env-kwargs`` writes ``KEY:VALUE``, as
    the rl-zoo does. Each caller reads the value as its flag's type. A missing separator or
    an empty name gets one line naming the flag and the form (with ``example``).
    """
    name, found, value = item.partition(sep)
    if not found or not name.strip():
        form = f"{label}{sep}VALUE" + (f" ({example})" if example else "")
        raise ValueError(f"{flag} expects {form}, got {item!r}")
    return name.strip(), value.strip()


def parse_assignments(
    items: list[str] | None,
    known: Any,
    coerce: Callable[[str, str], Any],
    example: str,
    what: str = "parameter",
    flag: str = "--set",
) -> dict[str, Any]:
    """``NAME=VALUE`` strings of ``flag`` as ``{name: coerce(name, text)}``, each name one of ``known``."""
    out: dict[str, Any] = {}
    for item in items or []:
        name, text = split_assignment(item, flag, example=example)
        if name not in known:
            raise ValueError(f"unknown {what} {name!r} in {flag}; known: {', '.join(sorted(known))}")
        out[name] = coerce(name, text)
    return out


class DeprecatedFlag(argparse.Action):
    """An old flag name kept for one version: stores into the new flag's dest, with a notice."""

    def __init__(self, option_strings: list[str], dest: str, new: str, **kwargs: Any) -> None:
        kwargs.setdefault("help", f"deprecated spelling of {new}")
        super().__init__(option_strings, dest, **kwargs)
        self.new = new

    def __call__(
        self, parser: argparse.ArgumentParser, ns: argparse.Namespace, values: Any, option: Any = None
    ) -> None:
        """Say the flag is deprecated, then store its value as the new flag would."""
        print(f"{parser.prog}: {option} is deprecated and will be removed; use {self.new}", file=sys.stderr)
        setattr(ns, self.dest, values)
