"""Every shell command in the README and the docs runs as written, its arguments checked by the real parsers.

Each ```bash block is run by bash itself (its loops, variables, brace expansions and line
continuations as a reader's shell would take them), with ``python``, ``make`` and the other
programs replaced by recorders: nothing is trained or computed, but every command that
would run is captured with its final arguments. Each is then parsed by the parser of the
command it names (``train.py``, ``python -m drill_env``, ``python -m agents.*``), so a
flag that does not exist, a value out of its choices, a shipped file that is not shipped,
a run folder that no documented training writes, or a ``--resume`` that would train no
further step fails here.
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import io
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
SEP = "\x1f"

# programs a documented command may call that are not drill_env's (their arguments are theirs)
OTHER_PROGRAMS = {"pip", "git", "mktemp", "bash", "tensorboard", "farm-bench", "mkdocs", "cat", "ls"}
# python modules that are not drill_env's
OTHER_MODULES = {"rl_zoo3.train", "pytest", "pip", "tensorboard"}

# bash prologue: no program on PATH, a recorder for every command bash would look up
PROLOGUE = f"""
PATH=/nonexistent
record() {{ local IFS='{SEP}'; printf '%s\\n' "$*"; }}
command_not_found_handle() {{ record "$@"; return 0; }}
cd() {{ return 0; }}
"""


def _blocks(page: Path) -> list[tuple[int, str]]:
    """The page's ```bash / ```sh blocks, with the line each starts on."""
    text = page.read_text()
    out = []
    for m in re.finditer(r"^```(bash|sh|shell)\n(.*?)^```", text, re.S | re.M):
        out.append((text[: m.start()].count("\n") + 1, m.group(2)))
    return out


@functools.cache
def _run_block(body: str) -> tuple[list[str], ...]:
    """The commands a block would run, each as its argv, in order (bash expands them; nothing runs)."""
    done = subprocess.run(
        ["/bin/bash", "--noprofile", "--norc", "-c", PROLOGUE + body],
        capture_output=True,
        text=True,
        timeout=30,
        cwd=ROOT,
    )
    assert done.returncode == 0, f"bash refused the block: {done.stderr.strip()}"
    return tuple(line.split(SEP) for line in done.stdout.splitlines() if line)


ALL = [(page, line, body) for page in PAGES for line, body in _blocks(page)]


def _parse(parser: argparse.ArgumentParser, args: list[str]) -> argparse.Namespace:
    """``parser.parse_args(args)``; an error becomes an AssertionError with argparse's message."""
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            return parser.parse_args(args)
        except SystemExit:
            raise AssertionError(err.getvalue().strip().splitlines()[-1]) from None


def _check_shipped_paths(argv: list[str]) -> None:
    """A value that names a shipped file (configs/..., drill_env/...) must exist."""
    for value in argv:
        for part in value.split(","):
            if re.match(r"^(configs|drill_env|sweeps)/\S+\.\w+$", part) and "{" not in part:
                assert (ROOT / part).exists(), f"{part} is not in the repository"


@functools.cache
def _train():
    """``train.py`` as a module (a script at the repository's root)."""
    sys.path.insert(0, str(ROOT))
    import train

    return train


def _train_runs(args: list[str]):
    return _train().parse_runs(args)


def _targets() -> set[str]:
    return set(re.findall(r"^([a-z][\w-]*):", (ROOT / "Makefile").read_text(), re.M))


@functools.cache
def _commands() -> tuple[tuple[Path, int, list[str]], ...]:
    """Every documented command, with where it is: (page, line, argv)."""
    return tuple((page, line, argv) for page, line, body in ALL for argv in _run_block(body))


def _run_folder(path: str) -> str | None:
    """The run folder a path reads (``runs/x`` of ``runs/x/best_model.zip``), or None outside runs/."""
    m = re.match(r"^(runs/[^/]+)", path)
    return m.group(1) if m else None


@functools.cache
def _written_runs(on_page: Path | None = None) -> dict[str, int]:
    """Every run folder a documented ``train.py`` command (or ``make train``) writes, with its total steps.

    ``on_page``: that page's trainings only. A folder trained more than once keeps the
    most steps any of its trainings runs.
    """
    from agents.zoo import load_hyperparams

    train = _train()
    out: dict[str, int] = {} if on_page else {"runs/ppo-default": 1_000_000}  # make train: configs/ppo.yml
    for page, _line, argv in _commands():
        if argv[:2] != ["python", "train.py"] or (on_page is not None and page != on_page):
            continue
        for run in _train_runs(argv[2:]):
            if run.resume:
                continue
            folder = run.out or f"runs/{run.algo}-{run.seed}"
            config = run.config or train.default_config(run.env, run.algo, run.library)[0]
            steps = run.timesteps or int(load_hyperparams(config, run.env).get("n_timesteps", 200_000))
            out[folder] = max(steps, out.get(folder, 0))
    return out


@pytest.mark.parametrize(
    "page,line,body",
    ALL,
    ids=[f"{p.relative_to(ROOT)}:{n}" for p, n, _ in ALL],
)
def test_the_documented_commands_parse(page, line, body):
    """Each command of the block is one of ours with arguments its parser takes, or a known other program."""
    from agents import compare, curves, evaluate, sweep
    from drill_env.cli import make_parser

    modules = {
        "drill_env": make_parser,
        "agents.compare": compare.make_parser,
        "agents.evaluate": evaluate.make_parser,
        "agents.curves": curves.make_parser,
        "agents.sweep": sweep.make_parser,
    }
    commands = _run_block(body)
    assert commands, "a shell block that runs nothing"
    for argv in commands:
        where = f"{page.relative_to(ROOT)}:{line}: {shlex.join(argv)}"
        program, args = argv[0], argv[1:]
        try:
            if program == "make":
                assert args and all(a in _targets() for a in args if not a.startswith("-")), "no such target"
            elif program == "python":
                _check_shipped_paths(args)
                if args[:1] == ["train.py"]:
                    for run in _train_runs(args[1:]):
                        if run.config:
                            assert (ROOT / run.config).exists(), f"--config {run.config} is not shipped"
                elif args[:1] == ["-m"] and args[1] in modules:
                    _parse(modules[args[1]](), args[2:])
                elif args[:1] == ["-m"]:
                    assert args[1] in OTHER_MODULES, f"python -m {args[1]} is not a module drill_env knows"
                else:
                    assert args[0].endswith(".py") and (ROOT / args[0]).exists(), "not a script in the repository"
            else:
                assert program in OTHER_PROGRAMS, f"{program} is not a program drill_env documents"
        except (AssertionError, ValueError) as exc:
            raise AssertionError(f"{where}\n  {exc}") from None


def test_every_run_folder_a_command_reads_is_one_a_documented_training_writes():
    """``--runs runs/x`` and ``--policy runs/x/...`` name folders that some train.py command writes."""
    written = _written_runs()
    missing = []
    for page, line, argv in _commands():
        if argv[0] != "python" or argv[1:2] != ["-m"] or not argv[2].startswith("agents."):
            continue
        reads, flag = [], None
        for a in argv[3:]:
            if a.startswith("--"):
                flag = a
            elif flag in ("--runs", "--policy"):
                reads.append(a)
        for path in reads:
            folder = _run_folder(path)
            if folder is not None and folder not in written:
                missing.append(f"{page.relative_to(ROOT)}:{line}: {folder}")
    assert not missing, "run folders no documented training writes:\n" + "\n".join(missing)


def test_a_documented_resume_trains_further():
    """``--resume R --timesteps T`` trains up to T in all: T must exceed what R's documented training ran."""
    everywhere = _written_runs()
    stale = []
    for page, line, argv in _commands():
        if argv[:2] == ["python", "train.py"]:
            for run in _train_runs(argv[2:]):
                before = _written_runs(page).get(run.resume) or everywhere.get(run.resume)
                if run.resume and before is not None and (run.timesteps is None or run.timesteps <= before):
                    stale.append(
                        f"{page.relative_to(ROOT)}:{line}: {run.resume} ran {before}, resumed to {run.timesteps}"
                    )
    assert not stale, "resumes that would train nothing:\n" + "\n".join(stale)


def _python_blocks() -> list[tuple[Path, int, str]]:
    """The ```python blocks of the README and the tutorials: short scripts a newcomer pastes as they are."""
    out = []
    for page in [ROOT / "README.md", *sorted((ROOT / "docs" / "tutorials").glob("*.md"))]:
        text = page.read_text()
        for m in re.finditer(r"^```python\n(.*?)^```", text, re.S | re.M):
            out.append((page, text[: m.start()].count("\n") + 1, m.group(1)))
    return out


@pytest.mark.parametrize("page,line,code", _python_blocks(), ids=[f"{p.name}:{n}" for p, n, _ in _python_blocks()])
def test_the_readme_and_tutorial_scripts_run(page, line, code, tmp_path):
    """Each runs to the end in a fresh interpreter, from an empty folder."""
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert done.returncode == 0, f"{page.relative_to(ROOT)}:{line}\n{done.stderr[-2000:]}"
