"""Imports point down only: a module never imports one of a layer above it, and no subpackage imports in a circle.

Every import counts, at module level and inside functions; only those under
``if TYPE_CHECKING:`` (annotations, never run) are left out.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

LAYERS: tuple[tuple[str, ...], ...] = (
    (
        "drill_env.io",
        "drill_env.timing",
        "drill_env.cli_support",
        "drill_env.lazy",
        "drill_env.errors",
        "drill_env.version",
        "drill_env.kernel_cache",
    ),  # ground floor
    ("drill_env.bit_laws",),  # the bit's laws on plain numbers, which the parameters and the kernels both evaluate
    ("drill_env.params", "drill_env.well"),  # the parameters: the lumped model's and a well's
    ("drill_env.dynamics",),  # the physics kernels and the simulator
    ("drill_env.starts", "drill_env.plotting"),  # start states and figures of a trajectory
    ("drill_env.continuation",),
    ("drill_env.calibration", "drill_env.envs"),
    (
        "drill_env.warmup",
        "drill_env.bench",
        "drill_env.cli",
        "drill_env.cli_wave",
        "drill_env.__main__",
        "drill_env",
    ),  # the package's top
    ("agents",),
    ("train",),
)
"""Bottom first. A module may import its own layer or lower ones."""


def _module(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _layer(name: str) -> int | None:
    best, rank = -1, None
    for i, group in enumerate(LAYERS):
        for prefix in group:
            if (name == prefix or name.startswith(prefix + ".")) and len(prefix) > best:
                best, rank = len(prefix), i
    return rank


def _imports(path: Path) -> list[tuple[int, str]]:
    tree = ast.parse(path.read_text())
    skip: set[int] = set()
    for node in ast.walk(tree):  # annotations-only imports
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            skip.update(id(n) for n in ast.walk(node))
    out = []
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.append((node.lineno, node.module))
    return [(line, name) for line, name in out if name.split(".")[0] in ("drill_env", "agents", "train")]


def _sources() -> list[Path]:
    return sorted([*(ROOT / "drill_env").rglob("*.py"), *(ROOT / "agents").rglob("*.py"), ROOT / "train.py"])


def test_every_import_points_down():
    bad = []
    for path in _sources():
        here = _module(path)
        rank = _layer(here)
        assert rank is not None, f"{here}: not in LAYERS; say where it belongs"
        for line, name in _imports(path):
            there = _layer(name)
            if there is not None and there > rank:
                bad.append(f"{path.relative_to(ROOT)}:{line}: {here} (layer {rank}) imports {name} (layer {there})")
    assert not bad, "\n".join(bad)


def test_no_subpackage_imports_in_a_circle():
    graph: dict[str, set[str]] = {}
    for path in _sources():
        here = _module(path)
        package = here.rsplit(".", 1)[0] if path.name != "__init__.py" else here
        for _, name in _imports(path):
            # a module of the same subpackage (the package's own __init__ re-exports, so it is left out)
            if name.startswith(package + ".") and name != here and path.name != "__init__.py":
                graph.setdefault(here, set()).add(name)

    def cycle_from(start: str) -> list[str] | None:
        stack = [(start, [start])]
        while stack:
            node, trail = stack.pop()
            for nxt in graph.get(node, ()):
                if nxt == start:
                    return trail + [start]
                if nxt not in trail:
                    stack.append((nxt, trail + [nxt]))
        return None

    cycles = {tuple(sorted(c)): c for c in (cycle_from(m) for m in graph) if c}
    assert not cycles, "\n".join(" -> ".join(c) for c in cycles.values())


def test_the_checks_can_fail(tmp_path, monkeypatch):
    """A planted upward import and a planted circle are found (a check that cannot fail proves nothing)."""
    import tests.test_layers as me

    pkg = tmp_path / "drill_env"
    (pkg / "dynamics").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "params.py").write_text("def f():\n    from drill_env.dynamics import model\n")
    (pkg / "dynamics" / "__init__.py").write_text("")
    (pkg / "dynamics" / "a.py").write_text("from drill_env.dynamics.b import x\n")
    (pkg / "dynamics" / "b.py").write_text("from drill_env.dynamics.a import y\n")
    (tmp_path / "agents").mkdir()
    (tmp_path / "train.py").write_text("")
    monkeypatch.setattr(me, "ROOT", tmp_path)
    try:
        me.test_every_import_points_down()
    except AssertionError as exc:
        assert "drill_env.params (layer 2) imports drill_env.dynamics (layer 3)" in str(exc)
    else:
        raise AssertionError("the upward import was not found")
    try:
        me.test_no_subpackage_imports_in_a_circle()
    except AssertionError as exc:
        assert "drill_env.dynamics.a" in str(exc) and "drill_env.dynamics.b" in str(exc)
    else:
        raise AssertionError("the circle was not found")


def test_no_module_outside_dynamics_reaches_a_private_name_of_it():
    """The kernels' face is public: outside ``drill_env.dynamics`` nothing imports or reads ``_name`` from it."""
    bad = []
    for path in _sources():
        here = _module(path)
        if here.startswith("drill_env.dynamics"):
            continue
        tree = ast.parse(path.read_text())
        aliases: set[str] = set()  # names bound to a dynamics module
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("drill_env.dynamics"):
                for a in node.names:
                    if a.name.startswith("_"):
                        bad.append(f"{path.relative_to(ROOT)}:{node.lineno}: imports {a.name} from {node.module}")
                    aliases.add(a.asname or a.name)
            elif isinstance(node, ast.ImportFrom) and node.module == "drill_env":
                aliases.update(a.asname or a.name for a in node.names if a.name == "dynamics")
            elif isinstance(node, ast.Import):
                aliases.update(a.asname for a in node.names if a.name.startswith("drill_env.dynamics") and a.asname)
        for node in ast.walk(tree):
            if (
                isinstance(node, ast.Attribute)
                and isinstance(node.value, ast.Name)
                and node.value.id in aliases
                and node.attr.startswith("_")
                and not node.attr.startswith("__")
            ):
                bad.append(f"{path.relative_to(ROOT)}:{node.lineno}: reaches {node.value.id}.{node.attr}")
    assert not bad, "\n".join(bad)
