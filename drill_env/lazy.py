"""Attributes of a package that import their module on first access (PEP 562).

``import drill_env`` registers the envs and nothing more; the names users reach for
(``drill_env.simulate``, ``drill_env.envs.DrillStringEnv``, ...) load when first used.
"""

from __future__ import annotations

import sys
from importlib import import_module
from typing import Any, Callable

__all__ = ["lazy_attributes"]


def lazy_attributes(package: str, names: dict[str, str]) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """``__getattr__`` and ``__dir__`` for ``package``, whose attributes ``names`` (name -> module) load lazily.

    The first access imports the module and stores the value on the package, so later
    accesses are plain attribute lookups.
    """

    def __getattr__(name: str) -> Any:  # noqa: N807 - the module-level hook's own name
        if name in names:
            value = getattr(import_module(names[name]), name)
            setattr(sys.modules[package], name, value)
            return value
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__() -> list[str]:  # noqa: N807
        return sorted(set(vars(sys.modules[package])) | set(names))

    return __getattr__, __dir__
