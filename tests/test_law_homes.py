"""Each bit law has one home: ``drill_env/bit_laws.py`` (scalars, for the kernels) and ``drill_env/dynamics/bit.py``.

The scan reads every source file's code (strings and comments left out) for the shapes of
the bit's laws written out by hand: the Stribeck law, the shaft's torque on the bit, the
contact's ageing and the WOB law's power. A new copy anywhere else fails, with its line.
The few places that stand apart on purpose are listed with their reason.
"""

from __future__ import annotations

import io
import re
import tokenize
from pathlib import Path

import numpy as np
import pytest

from drill_env.dynamics import bit
from drill_env.dynamics import kernels as K
from drill_env.dynamics.model import pack
from drill_env.dynamics.state import StateIndex
from drill_env.params import ModelParams, preset

ROOT = Path(__file__).resolve().parents[1]

LAW_SHAPES = {
    "the Stribeck law": re.compile(r"(mu_sb|mus)-(\w+\.)?(mu_cb|muc)\b|exp\(-\(?([\w.]*abs\()?\(?[\w.]*lam"),
    "the shaft's torque on the bit": re.compile(r"-[\w.]*\bk_?b\*[\w.\[\]\-+ ]+\+[\w.]*\bc_?b\*"),
    "the contact's ageing": re.compile(r"(log1p|expm1)\(-?[\w.]*(theta|age|ratio)"),
    "the WOB law's power": re.compile(r"\*\*\(?alpha"),
}
"""What a law looks like written out (on code with its spaces removed)."""

HOMES = ("drill_env/bit_laws.py", "drill_env/dynamics/bit.py")

STANDING_APART = {
    "drill_env/dynamics/scipy_reference.py": "the tests' independent reference: the model written again on purpose",
    "drill_env/calibration/scipy_replay.py": "the replay's independent reference for the tests, written again",
    "drill_env/calibration/replay_fit.py": "the replay fit's NumPy law for curve_fit: NumPy's SIMD exp differs from "
    "libm's in the last bit, so the kernels' form would move the calibrated presets",
    "drill_env/dynamics/kernels/laws.py": "steady_memory_torque's growth written out: through a shared helper "
    "LLVM folds it otherwise and the continuation with memory moves in its last bits",
}
"""Files that may write a law again, and why (each must still match, or it leaves this list)."""


def _code_lines(path: Path) -> dict[int, str]:
    lines: dict[int, list[str]] = {}
    for tok in tokenize.generate_tokens(io.StringIO(path.read_text()).readline):
        if tok.type not in (tokenize.COMMENT, tokenize.STRING):
            lines.setdefault(tok.start[0], []).append(tok.string)
    return {n: "".join(parts) for n, parts in lines.items()}


def law_copies(root: Path) -> list[str]:
    """Every line outside the homes that writes out a bit law: ``path:line: law``."""
    found = []
    for path in sorted([*(root / "drill_env").rglob("*.py"), *(root / "agents").rglob("*.py")]):
        rel = path.relative_to(root).as_posix()
        if rel in HOMES:
            continue
        for n, text in _code_lines(path).items():
            found += [f"{rel}:{n}: {law}" for law, shape in LAW_SHAPES.items() if shape.search(text)]
    return found


def test_each_bit_law_has_one_home():
    copies = law_copies(ROOT)
    stray = [c for c in copies if c.split(":")[0] not in STANDING_APART]
    assert not stray, "a bit law written again outside drill_env/bit_laws.py and dynamics/bit.py:\n" + "\n".join(stray)
    listed = {c.split(":")[0] for c in copies}
    assert set(STANDING_APART) <= listed, (
        f"no longer writes a law: drop from STANDING_APART {set(STANDING_APART) - listed}"
    )


def test_the_scan_finds_a_planted_copy(tmp_path):
    (tmp_path / "drill_env").mkdir()
    (tmp_path / "agents").mkdir()
    (tmp_path / "drill_env" / "mine.py").write_text(
        "def friction(q, w, x, yr, yb):\n"
        "    mu = q.mu_cb + (q.mu_sb - q.mu_cb) * np.exp(-(q.lambda_b * w))  # a Stribeck law\n"
        "    tau = -q.k_b * x + q.c_b * (yr - yb)\n"
        "    return mu, tau, np.log1p(theta / q.ageing_time)\n"
    )
    found = law_copies(tmp_path)
    assert any("mine.py:2: the Stribeck law" in f for f in found)
    assert any("mine.py:3: the shaft's torque" in f for f in found)
    assert any("mine.py:4: the contact's ageing" in f for f in found)


def test_the_parameters_hold_fields_not_physics():
    for name in (
        "bit_load",
        "friction_coefficient",
        "breakaway_torque",
        "bit_torque_at",
        "static_friction_coefficient",
    ):
        assert not hasattr(ModelParams, name), f"ModelParams.{name}: the law lives in drill_env.dynamics.bit"
    assert "bit_laws" not in (ROOT / "drill_env" / "params.py").read_text()


@pytest.mark.parametrize("name", ["field", "rig-calibrated-free"])
def test_numpy_torque_on_bit_is_the_kernels(name):
    """bit.state_reaction_torque (NumPy) and the kernels' reaction_torque agree on random states."""
    q = preset(name)
    idx = StateIndex(q.n_disks)
    rng = np.random.default_rng(7)
    states = rng.normal(size=(200, idx.dim)) * np.array([5.0, 0.3] * (idx.dim // 2))
    p = pack(q)
    ours = bit.state_reaction_torque(q, states)
    kernels = np.array([K.reaction_torque(z, p) for z in states])
    np.testing.assert_allclose(ours, kernels, rtol=1e-13, atol=1e-13)
    twist = bit.twist_for_reaction(q, 2.5, 8.0, 3.0)
    assert bit.reaction_torque(q, twist, 8.0, 3.0) == pytest.approx(2.5, rel=1e-13)
