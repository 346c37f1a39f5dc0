"""The kernels' vector field against the independent SciPy reference's (the paper's equations)."""

import math

import numpy as np
import pytest

from drill_env.dynamics import bit
from drill_env.dynamics import kernels as K
from drill_env.dynamics.equilibria import constant_rotation_speed
from drill_env.dynamics.model import StateIndex, controls, equilibrium_state, pack
from drill_env.dynamics.scipy_reference import slip_field, stick_field
from drill_env.params import preset


def field(z, mode, q, ctrl):
    dz = np.empty_like(z)
    K.vector_field(z, mode, pack(q), ctrl, dz)
    return dz


@pytest.fixture(scope="module")
def rng():
    return np.random.default_rng(1)


def test_four_disk_model_matches_the_paper_in_slip_and_stick(rng):
    q = preset("field")
    for _ in range(20):
        z = np.zeros(StateIndex(4).dim)
        z[:7] = rng.normal(size=7) * [1, 3, 1, 3, 1, 3, 1]
        z[6] = abs(z[6])
        wob = rng.uniform(0, 6e4)
        u = rng.uniform(0, 6000)
        ctrl = np.array([u, wob])
        assert field(z, K.SLIP, q, ctrl)[:7] == pytest.approx(slip_field(q, wob, u)(0.0, z[:7]), rel=1e-12, abs=1e-12)
        z[6] = 0.0
        assert field(z, K.STICK, q, ctrl)[:7] == pytest.approx(stick_field(q, u)(0.0, z[:7]), rel=1e-12, abs=1e-12)
        assert K.reaction_torque(z, pack(q)) == pytest.approx(q.c_b * z[4] - q.k_b * z[5])


def test_general_chain_matches_the_matrix_form(rng):
    """J Phi'' + C Phi' + K Phi + T = U with the tridiagonal C and K of MODEL.md section 1."""
    n_pipe = 3
    q = preset("field").replace(n_pipe=n_pipe)
    n = n_pipe + 3
    J = np.diag([q.J_t] + [q.J_p] * n_pipe + [q.J_r, q.J_b])
    kc = [q.k_p] * n_pipe + [q.k_r, q.k_b]
    cc = [q.c_p] * n_pipe + [q.c_r, q.c_b]
    Km = np.zeros((n, n))
    Cm = np.zeros((n, n))
    for i, (k, c) in enumerate(zip(kc, cc)):
        for M, v in ((Km, k), (Cm, c)):
            M[i, i] += v
            M[i + 1, i + 1] += v
            M[i, i + 1] -= v
            M[i + 1, i] -= v
    Cm[0, 0] += q.c_rt
    Cm[-1, -1] += q.c_rb
    idx = StateIndex(n)
    for _ in range(10):
        phi = rng.normal(size=n)
        omega = rng.normal(size=n)
        omega[-1] = abs(omega[-1]) + 0.1
        wob, u = 2e4, 3000.0
        z = np.zeros(idx.dim)
        z[idx.speeds()] = omega
        z[idx.twists()] = np.diff(phi)
        t_b = q.R_b * wob * (q.mu_cb + (q.mu_sb - q.mu_cb) * math.exp(-q.lambda_b * omega[-1]))
        acc = np.linalg.solve(J, np.r_[u, np.zeros(n - 1)] - Cm @ omega - Km @ phi - np.r_[np.zeros(n - 1), t_b])
        dz = field(z, K.SLIP, q, np.array([u, wob]))
        assert dz[idx.speeds()] == pytest.approx(acc, rel=1e-10, abs=1e-10)
        assert dz[idx.twists()] == pytest.approx(np.diff(omega))
        assert dz[idx.table_angle] == omega[0]


@pytest.mark.parametrize(
    ("name", "changes", "mode"),
    [
        ("field", {}, K.SLIP),
        ("field", {}, K.STICK),
        ("field", {"drive": "dc_motor"}, K.SLIP),
        ("field", {"n_pipe": 4}, K.SLIP),
        ("field", {"bit_law": "karnopp"}, K.SLIP_NEG),
        ("field", {"bit_law": "karnopp"}, K.BAND_FWD),
        ("rig-shaft1", {}, K.SLIP),
        ("field", {"wob_exponent": 0.6, "wob_reference": 2.5e4}, K.SLIP),
        # friction with memory: the contact age couples to the bit in every sliding mode
        ("field", {"contact_ageing": 0.01, "ageing_time": 0.5, "memory_slip": 0.5}, K.SLIP),
        ("field", {"contact_ageing": 0.01, "ageing_time": 0.5, "memory_slip": 0.5}, K.STICK),
        ("field", {"contact_ageing": 0.01, "bit_law": "karnopp"}, K.SLIP_NEG),
        ("field", {"contact_ageing": 0.01, "bit_law": "karnopp"}, K.BAND_FWD),
    ],
)
def test_jacobian_matches_finite_differences(rng, name, changes, mode):
    q = preset(name).replace(**changes)
    p = pack(q)
    ctrl = controls(q)
    d = StateIndex(q.n_disks).dim
    z = rng.normal(size=d) * 0.5
    z[2 * q.n_disks - 2] = -0.7 if mode == K.SLIP_NEG else 0.8
    z[StateIndex(q.n_disks).contact_age] = 0.9  # an age > 0 (the law counts one below 0 as 0)
    jac = np.empty((d, d))
    K.jacobian(z, mode, p, ctrl, jac)
    fd = np.empty((d, d))
    for j in range(d):
        e = np.zeros(d)
        e[j] = 1e-6 * max(1.0, abs(z[j]))
        fp, fm = field(z + e, mode, q, ctrl), field(z - e, mode, q, ctrl)
        fd[:, j] = (fp - fm) / (2 * e[j])
    assert jac == pytest.approx(fd, rel=1e-6, abs=1e-6 * np.abs(fd).max())
    idx = StateIndex(q.n_disks)
    assert (jac[idx.bit_speed, idx.contact_age] != 0.0) == (q.memory and mode != K.STICK)


@pytest.mark.parametrize(
    "changes", [{}, {"n_pipe": 5}, {"drive": "dc_motor"}, {"wob_exponent": 0.6, "wob_reference": 2.5e4}]
)
def test_constant_rotation_equilibrium_is_a_fixed_point(changes):
    q = preset("field").replace(**changes)
    w = constant_rotation_speed(q, 2.0e4)
    z = equilibrium_state(q, w, 2.0e4)
    dz = field(z, K.SLIP, q, controls(q, wob=2.0e4))
    dz[StateIndex(q.n_disks).table_angle] -= w  # the angle keeps turning
    assert np.abs(dz).max() < 1e-9


def test_dc_motor_saturates_the_voltage():
    q = preset("rig-shaft1")
    p = pack(q)
    assert K.drive_voltage(p, 50.0) == 12.0
    assert K.drive_voltage(p, -50.0) == -12.0
    z = np.zeros(StateIndex(4).dim)
    dz_sat = field(z, K.STICK, q, np.array([50.0, 100.0]))
    dz_max = field(z, K.STICK, q, np.array([12.0, 100.0]))
    assert dz_sat[StateIndex(4).current] == dz_max[StateIndex(4).current] == pytest.approx(12.0 / q.armature_inductance)


@pytest.mark.parametrize("alpha", [0.5, 1.5])
def test_wob_law_scales_the_bit_torque_by_a_power_of_the_wob(alpha):
    """T_b = R_b mu_b(w) W_ref (W / W_ref)^alpha, by hand: in slip, at break-away, and the WOB it inverts to."""
    w_ref, wob, w = 2.5e4, 3.1e4, 1.3
    q = preset("field").replace(wob_exponent=alpha, wob_reference=w_ref)
    load = w_ref * (wob / w_ref) ** alpha
    mu = q.mu_cb + (q.mu_sb - q.mu_cb) * math.exp(-q.lambda_b * w)
    assert K.slip_friction(w, pack(q), wob) == pytest.approx(q.R_b * load * mu, rel=1e-13)
    assert bit.bit_load(q, wob) == pytest.approx(load, rel=1e-13) and bit.wob_for_load(q, load) == pytest.approx(wob)
    # the stuck bit breaks away when the reaction torque reaches mu_s R_b W_ref (W/W_ref)^alpha
    idx = StateIndex(q.n_disks)
    z = np.zeros(idx.dim)
    z[2 * q.n_disks - 3] = -q.mu_sb * q.R_b * load / q.k_b * (1.0 - 1e-9)
    assert K.consistent_mode(z, -1, pack(q), np.array([0.0, wob])) == K.STICK
    z[2 * q.n_disks - 3] = -q.mu_sb * q.R_b * load / q.k_b * (1.0 + 1e-9)
    assert K.consistent_mode(z, -1, pack(q), np.array([0.0, wob])) == K.SLIP
    # at the reference WOB the law is the proportional one, and alpha = 1 ignores the reference
    assert K.slip_friction(w, pack(q), w_ref) == pytest.approx(K.slip_friction(w, pack(preset("field")), w_ref))
    assert bit.bit_load(preset("field").replace(wob_reference=123.0), wob) == wob


def test_wob_law_needs_a_reference():
    with pytest.raises(ValueError, match="wob_reference.*allowed range wob_reference > 0"):
        preset("field").replace(wob_exponent=0.7)
    with pytest.raises(ValueError, match="wob_exponent"):
        preset("field").replace(wob_exponent=5.0, wob_reference=1.0)


@pytest.mark.parametrize("alpha", [0.27, 1.6])
def test_wob_law_is_smooth_through_zero_wob(alpha):
    """Below 5 % of W_ref the load is a quadratic through 0 with the power's value and slope at the knee."""
    from drill_env.bit_laws import WOB_LAW_KNEE

    q = preset("field").replace(wob_exponent=alpha, wob_reference=2.0e4)
    p = pack(q)
    knee = WOB_LAW_KNEE * 2.0e4
    h = 1e-3
    for w in (knee, 0.0):
        left, right = K.bit_load(p, w - h), K.bit_load(p, w + h)
        slope = (right - left) / (2 * h)
        assert np.isfinite(slope) and slope > 0
        # one-sided slopes agree (C1), and the value is continuous
        assert (K.bit_load(p, w + h) - K.bit_load(p, w)) / h == pytest.approx(slope, rel=1e-3)
    assert K.bit_load(p, knee) == pytest.approx(2.0e4 * WOB_LAW_KNEE**alpha, rel=1e-12)
    assert K.bit_load(p, 0.0) == 0.0 and K.bit_load(p, -100.0) == -K.bit_load(p, 100.0)
    for w in (10.0, 500.0, 3.0e4):  # the inverse, on both sides of the knee
        assert bit.wob_for_load(q, bit.bit_load(q, w)) == pytest.approx(w, rel=1e-10)
        assert bit.bit_load(q, w) == pytest.approx(K.bit_load(p, w), rel=1e-12)
