"""Rigid connections: disks joined much stiffer than the rest integrate as one body.

The calibrated rig's top assembly (table, pipe disk, collar) is joined 1000 times stiffer
than its shaft. With ``rigid_joint_ratio`` it is one body and the simulator steps at 1 ms
instead of 0.1 ms. The checks hold the rigid chain to the stiff one it replaces: the
closed-loop stick-slip the calibration compares with a record, and the continuation's
equilibrium points, to well inside the calibration's own posterior spread.
"""

import numpy as np
import pytest

from drill_env.calibration.closed_loop import _closed_loop_measures, closed_loop_run
from drill_env.continuation.equilibria import TEST_HOPF, boundary_equilibrium_value, slip_equilibria
from drill_env.continuation.system import ContinuationSystem
from drill_env.dynamics import kernels as K
from drill_env.dynamics.model import equilibrium_state, pack, simulate
from drill_env.envs.config import posterior_draws
from drill_env.params import ModelParams, preset


@pytest.fixture(scope="module")
def rigid() -> ModelParams:
    return preset("rig-calibrated")


@pytest.fixture(scope="module")
def stiff(rigid: ModelParams) -> ModelParams:
    return rigid.replace(rigid_joint_ratio=0.0, time_step=1e-4)


def test_the_calibrated_top_assembly_is_one_body(rigid: ModelParams, stiff: ModelParams) -> None:
    chain = rigid.chain()
    assert chain.bodies == ("table+pipe1+collar", "bit")
    assert chain.inertia == pytest.approx((rigid.J_t + rigid.J_p + rigid.J_r, rigid.J_b), rel=1e-15)
    assert chain.stiffness == (rigid.k_b,) and chain.damping == (rigid.c_b,)
    assert rigid.n_disks == 2 and stiff.n_disks == 4
    assert pack(rigid)[K.P_N] == 2 and len(pack(rigid)) == K.P_CHAIN + 2 + 1 + 1


def test_a_rigid_connection_in_the_middle_merges_its_two_disks() -> None:
    # the paper's rig: its BHA-to-bit coupling (2000 N m/rad) against shaft halves of ~1.5
    q = preset("rig-shaft1").replace(rigid_joint_ratio=100.0)
    chain = q.chain()
    assert chain.bodies == ("table", "pipe1", "collar+bit")
    assert chain.stiffness == (q.k_p, q.k_r)
    assert chain.inertia[-1] == pytest.approx(q.J_r + q.J_b)


@pytest.mark.parametrize("ratio", [0.5, 1.0, 1.999])
def test_a_ratio_below_two_is_refused_with_its_range(ratio: float) -> None:
    with pytest.raises(ValueError, match=r"rigid_joint_ratio = .*allowed 0 .* or at least 2"):
        preset("rig-calibrated").replace(rigid_joint_ratio=ratio)


def test_the_rigid_body_turns_as_the_stiff_disks_do(rigid: ModelParams, stiff: ModelParams) -> None:
    # constant rotation: the stiff chain's top disks all turn at one speed, and the
    # rigid chain carries the same torque through its one spring
    speed = 8.0
    z_rigid = equilibrium_state(rigid, speed)
    z_stiff = equilibrium_state(stiff, speed)
    assert z_rigid[1] == pytest.approx(z_stiff[5], rel=1e-12)  # the shaft's twist
    assert z_rigid[3] == pytest.approx(z_stiff[7], rel=1e-12)  # the armature current


@pytest.fixture(scope="module")
def posterior_spread(rigid: ModelParams) -> dict[float, float]:
    """Width of the calibration posterior's 90 % band of the closed-loop stick fraction, per WOB."""
    draws = [rigid.replace(**d) for d in posterior_draws("rig-calibrated", "eval")[:24]]
    out = {}
    for wob in (660.0, 720.0):
        sf = [m["stick_fraction"] for m in _closed_loop_measures(closed_loop_run(draws, 12.0, wob, 1e-3), 1000.0)]
        out[wob] = float(np.percentile(sf, 95) - np.percentile(sf, 5))
    return out


@pytest.mark.parametrize("wob", [660.0, 720.0])
def test_closed_loop_stick_slip_agrees_with_the_stiff_chain(
    rigid: ModelParams, stiff: ModelParams, posterior_spread: dict[float, float], wob: float
) -> None:
    runs = [closed_loop_run([q], 12.0, wob, 1e-3) for q in (stiff, rigid)]
    m_stiff, m_rigid = (_closed_loop_measures(r, 1000.0)[0] for r in runs)
    assert m_stiff["stick_fraction"] > 0.1  # both stick-slip here
    difference = abs(m_rigid["stick_fraction"] - m_stiff["stick_fraction"])
    assert difference <= 0.02
    assert difference <= 0.1 * posterior_spread[wob]  # far inside what the calibration knows
    assert m_rigid["period_s"] == pytest.approx(m_stiff["period_s"], rel=0.01)
    assert m_rigid["bit_speed_p99"] == pytest.approx(m_stiff["bit_speed_p99"], rel=0.01)


def test_one_millisecond_steps_match_a_tenth_of_them(rigid: ModelParams) -> None:
    fine = rigid.replace(time_step=1e-4)
    a = simulate(rigid, 3.0, wob=700.0, record_every=10)
    b = simulate(fine, 3.0, wob=700.0, record_every=100)
    assert len(a.events_of("stick->slip")) == len(b.events_of("stick->slip")) > 3
    t_a = np.array([e.t for e in a.events_of("stick->slip")])
    t_b = np.array([e.t for e in b.events_of("stick->slip")])
    assert np.max(np.abs(t_a - t_b)) < 1e-4


def _hopf_and_beb(q: ModelParams) -> tuple[float, float]:
    system = ContinuationSystem(q, "wob")
    eq = slip_equilibria(system, 0.0, 1000.0)
    hopfs = [eq.value(pt) for k, pt in eq.branch.special if k == TEST_HOPF]
    assert len(hopfs) == 1  # the pair that turns real above it is no second Hopf point
    return hopfs[0], boundary_equilibrium_value(system, 0.0, 1000.0)


def test_the_continuation_points_agree_with_the_stiff_chain(rigid: ModelParams, stiff: ModelParams) -> None:
    h_rigid, beb_rigid = _hopf_and_beb(rigid)
    h_stiff, beb_stiff = _hopf_and_beb(stiff)
    # the posterior's 90 % interval of the WOB law's reference alone spans tens of newtons
    assert h_rigid == pytest.approx(h_stiff, abs=2.0)
    assert beb_rigid == pytest.approx(beb_stiff, abs=0.05)


def test_the_calibrated_env_steps_at_its_models_own_time_step() -> None:
    import gymnasium as gym

    import drill_env  # noqa: F401  (registers the envs)

    free_env = gym.make("drill_env/DrillRigCalibrated-v0").unwrapped  # rig-calibrated-free, J_b 1e-4
    assert free_env.cfg.time_step == 2.5e-4 and free_env.batch.index.dim == 6
    rigid_env = gym.make(
        "drill_env/DrillRigCalibrated-v0", model="rig-calibrated", posterior="rig-calibrated"
    ).unwrapped
    assert rigid_env.cfg.time_step == 1e-3 and rigid_env.batch.index.dim == 6
    stiff_env = gym.make("drill_env/DrillRigCalibrated-v0", model="rig-calibrated-16s", posterior="rig-calibrated-16s")
    assert stiff_env.unwrapped.cfg.time_step == 1e-4 and stiff_env.unwrapped.batch.index.dim == 10
