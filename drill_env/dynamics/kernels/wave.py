"""The distributed torsional string: waves carried exactly along their characteristics.

Along measured depth ``x`` (down), with ``w`` the angular speed, ``tau`` the torque the pipe
passes down, ``J`` the polar moment, ``G`` the shear modulus and ``rho`` the density,

    rho J dw/dt = -d tau/dx - f,        d tau/dt = -G J dw/dx,

where ``f`` is the side and viscous friction torque per metre. With ``c = sqrt(G / rho)``
and the impedance ``zeta = J sqrt(G rho)``, ``D = tau + zeta w`` travels down at ``c`` and
``U = tau - zeta w`` travels up, both unchanged where there is no friction. The grid
puts a node every ``c dt`` so that in one step each invariant moves exactly one cell (CFL 1,
no numerical dispersion or diffusion). The friction of the half cells on either side of a
node acts at the node, which has no inertia of its own (the pipe's inertia is in the
waves): a node whose net torque ``D_in - U_in`` is within its static friction stays stuck,
exactly; a sliding node moves at

    w = (D_in - U_in - sign(w) F_k) / (zeta_above + zeta_below + k_v),

where ``k_v`` is the mud's viscous torque per unit speed on its half cells, and it sticks
when that speed would change sign and the net torque is within its static friction. Its
kinetic friction falls from the static level with its speed as ``exp(-|w| / v_s)`` when
``v_s > 0``, evaluated at the node's speed a step earlier. A section boundary is a node
with different impedances above and below: the reflection and transmission are exact.

The ends: the top drive (inertia ``J_td``) with its controller, stepped implicitly with
the pipe's torque at the top ``tau_0 = U_in + zeta w_0``; the bit, with an optional lumped
inertia, its half cell's side friction and the bit-rock law of the lumped model
(:func:`drill_env.dynamics.kernels.laws.slip_friction` on packed parameters), stepped
implicitly with its stick decided as the nodes' is (Moreau's time stepping).

The top drive's controller, inside the step (a drive's electronics run far faster than any
agent): ``w_ref = r - k_z (tau_0 - tau_lp)``, where ``r`` is the setpoint ``w_sp`` reached at a
limited rate (a drive's ramp) (``k_z = 1/zeta`` for Z-Torque, 0 for the rest;
``tau_lp`` the torque's low-pass, the slow loop that keeps the mean speed), and
``T = T_ff + k_p (w_ref - w_0) + k_i int (w_ref - w_0)``, clipped at the drive's limit, with
the integral held while the torque is clipped. ``DRIVE_SPEED`` imposes ``w_0 = w_sp``
instead (an ideal speed source). Everything is plain arrays, one lane a well, lanes in
parallel.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from drill_env.dynamics.kernels.constants import _FAST
from drill_env.dynamics.kernels.laws import slip_friction

# drive parameters, one row a lane: offsets
WD_MODE = 0  # DRIVE_CONTROLLED or DRIVE_SPEED
WD_J = 1  # top drive inertia (kg m^2)
WD_C = 2  # its viscous loss (N m s/rad)
WD_TMAX = 3  # torque limit (N m)
WD_KP = 4  # proportional gain (N m s/rad)
WD_KI = 5  # integral gain (N m/rad)
WD_KZ = 6  # torque feedback into the speed reference (rad/s per N m): 1/zeta for Z-Torque
WD_LP_RATE = 7  # 1 / time constant of the torque's low-pass (1/s)
WD_TFF = 8  # torque feed-forward (N m): the whole torque when k_p = k_i = 0
WD_WSP = 9  # speed setpoint (rad/s)
WD_RAMP = 10  # the largest rate the speed reference moves towards the setpoint (rad/s^2; 0: at once)
N_DRIVE = 11

DRIVE_CONTROLLED = 0.0
DRIVE_SPEED = 1.0

# bit-end parameters: offsets
WB_J = 0  # lumped inertia at the bit (kg m^2)
WB_WOB = 1  # weight on bit (N); 0 off bottom
WB_C = 2  # viscous loss at the bit (N m s/rad)
N_BIT = 3

# the top drive's own state: offsets
WT_INT = 0  # the controller's integral (rad)
WT_LP = 1  # the torque's low-pass (N m)
WT_TORQUE = 2  # the drive torque of the last step (N m)
WT_ANGLE = 3  # top drive angle (rad)
WT_BIT_ANGLE = 4  # bit angle (rad)
WT_TIME = 5  # the lane's time (s)
WT_REF = 6  # the speed reference, ramping towards the setpoint (rad/s)
WT_BIT_STUCK = 7  # time the bit has spent stuck (s): what an env's stick fraction counts
WT_TORQUE_INT = 8  # integral of the pipe's torque at the surface (N m s): what a torque sub averages
N_TOP = 9

# energy ledger: offsets (J)
E_DRIVE = 0  # work the drive torque does
E_SIDE = 1  # dissipated by side and viscous friction along the string
E_BIT = 2  # dissipated at the bit (bit-rock friction and its viscous loss)
E_TOP = 3  # the top drive's own viscous loss
N_ENERGY = 4

# recorded channels: offsets
R_TIME = 0
R_TOP_SPEED = 1
R_TOP_TORQUE = 2  # torque the pipe carries at the top (what a rig's torque sub reads)
R_DRIVE_TORQUE = 3
R_BIT_SPEED = 4
R_BIT_TORQUE = 5  # torque on bit from the pipe
R_STUCK_NODES = 6  # share of the string's nodes at rest
N_RECORD = 7


WEAKEN_STEP = 0.0  # static friction below the weakening speed, kinetic above (Aarsnes & Shor)
WEAKEN_EXP = 1.0  # kinetic + (static - kinetic) exp(-|w| / weakening speed)


@njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def _kinetic(fs: float, fk: float, speed: float, vw: float, form: float) -> float:
    """Side friction of a sliding node at ``speed`` between its static ``fs`` and kinetic ``fk`` levels."""
    if form == WEAKEN_STEP:
        return fs if abs(speed) < vw else fk
    return fk + (fs - fk) * np.exp(-abs(speed) / vw)


@njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def _drive_step(drv: np.ndarray, top: np.ndarray, w0: float, uin: float, z0: float, dt: float) -> float:
    """One implicit step of the top drive; updates ``top`` and returns its new speed."""
    ref = drv[WD_WSP]
    rate = drv[WD_RAMP]
    if rate > 0.0:  # a drive ramps its setpoint: the reference moves at most rate dt a step
        gap = ref - top[WT_REF]
        if abs(gap) > rate * dt:
            ref = top[WT_REF] + (rate * dt if gap > 0 else -rate * dt)
    top[WT_REF] = ref
    if drv[WD_MODE] == DRIVE_SPEED:
        w = ref
        top[WT_TORQUE] = drv[WD_J] * (w - w0) / dt + uin + z0 * w + drv[WD_C] * w
        return w
    jd = drv[WD_J] / dt
    kp, ki, kz = drv[WD_KP], drv[WD_KI], drv[WD_KZ]
    # error e = a - b w: the speed reference takes the pipe torque uin + z0 w (Z-Torque's term)
    a = ref - kz * (uin - top[WT_LP])
    b = 1.0 + kz * z0
    g = kp + ki * dt
    w = (jd * w0 + drv[WD_TFF] + ki * top[WT_INT] + g * a - uin) / (jd + z0 + drv[WD_C] + g * b)
    e = a - b * w
    torque = drv[WD_TFF] + kp * e + ki * (top[WT_INT] + dt * e)
    tmax = drv[WD_TMAX]
    if abs(torque) > tmax:  # clipped: the torque is the limit, the integral is held (anti-windup)
        torque = tmax if torque > 0 else -tmax
        w = (jd * w0 + torque - uin) / (jd + z0 + drv[WD_C])
    else:
        top[WT_INT] += dt * e
    top[WT_TORQUE] = torque
    tau0 = uin + z0 * w
    top[WT_LP] += dt * drv[WD_LP_RATE] * (tau0 - top[WT_LP])
    return w


@njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def _bit_step(
    din: float,
    w_old: float,
    zn: float,
    fs: float,
    fk: float,
    kv: float,
    vw: float,
    form: float,
    bit: np.ndarray,
    p: np.ndarray,
    dt: float,
) -> float:
    """One implicit step of the bit end (Moreau): its new speed, 0 when it sticks."""
    jd = bit[WB_J] / dt
    wob = bit[WB_WOB]
    s = din + jd * w_old  # net torque at rest, its momentum included
    zs = jd + zn + kv + bit[WB_C]
    t_static = fs
    if wob > 0.0:
        t_static += slip_friction(0.0, p, wob)
    if abs(s) <= t_static:
        return 0.0
    sgn = 1.0 if s > 0 else -1.0
    a = abs(s)
    # solve zs v + F(v) = a for v > 0, F(v) the kinetic resistance; F(0) = t_static < a, so the
    # root lies in (0, a / zs]: safeguarded Newton in that bracket
    lo, hi = 0.0, a / zs
    v = min(
        max(
            (a - _kinetic(fs, fk, w_old, vw, form) - (slip_friction(abs(w_old), p, wob) if wob > 0 else 0.0)) / zs, 0.0
        ),
        hi,
    )
    for _ in range(40):
        f = _kinetic(fs, fk, v, vw, form)
        fp = 0.0
        if form == WEAKEN_EXP:
            fp = -(fs - fk) / vw * np.exp(-v / vw)
        if wob > 0.0:
            f += slip_friction(v, p, wob)
            eps = 1e-7 * (1.0 + v)
            fp += (slip_friction(v + eps, p, wob) - slip_friction(v, p, wob)) / eps
        g = zs * v + f - a
        if g > 0:
            hi = v
        else:
            lo = v
        if abs(g) <= 1e-12 * (a + 1.0):
            break
        d = zs + fp
        nv = v - g / d if d > 0 else 0.5 * (lo + hi)
        if not (lo < nv < hi):
            nv = 0.5 * (lo + hi)
        v = nv
    return sgn * v


LANES = 8
"""Wells a batch's worker steps side by side: one AVX register of float64 holds 4, two hold 8."""


@njit(cache=True, error_model="numpy", fastmath=_FAST)
def wave_lanes(
    d_inv: np.ndarray,
    u_inv: np.ndarray,
    w: np.ndarray,
    za: np.ndarray,
    zb: np.ndarray,
    fs: np.ndarray,
    fk: np.ndarray,
    kv: np.ndarray,
    vw: np.ndarray,
    form: np.ndarray,
    drv: np.ndarray,
    bit: np.ndarray,
    p: np.ndarray,
    top: np.ndarray,
    energy: np.ndarray,
    dt: np.ndarray,
    n_steps: np.ndarray,
    rec: np.ndarray,
    rec_every: int,
    profile: np.ndarray,
) -> None:
    """Advance ``L`` wells side by side, lane ``l`` by ``n_steps[l]`` steps of its CFL-1 step ``dt[l]``, in place.

    Node arrays are ``(n + 1, L)``, node ``j`` of lane ``l`` at ``[j, l]``, so that the inner
    loop over lanes runs in SIMD registers. ``d_inv[j]`` is the down-going invariant leaving
    node ``j`` (it reaches ``j + 1`` next step), ``u_inv[j]`` the up-going one; ``w`` the
    nodes' speeds. A node's sliding direction is its speed's sign, 0 stuck (a sliding node's
    speed is never exactly 0: it slides on only while its speed keeps its sign, and breaks
    loose only with a net torque beyond its static friction), so it is not stored.
    ``za[j]``/``zb[j]`` are the impedances above and below node ``j``; ``fs``, ``fk``, ``kv``
    its static and kinetic side-friction torques and viscous rate (its half cells'). Per
    lane: ``vw``, ``form`` (the weakening), ``drv`` (``WD_*``), ``bit`` (``WB_*``), ``p`` (the
    bit law packed as the lumped model's), ``top`` (``WT_*``), ``energy`` (``E_*``). Every
    ``rec_every``-th step of a lane fills a row of ``rec[l]`` (``R_*``) and, while ``profile``
    has rows, of ``profile[l]`` (the nodes' speeds). A lane past its own steps waits: its
    values are kept as they are. Every lane has the same weakening ``form``.
    """
    m, n_lanes = w.shape
    n = m - 1
    n_rec = rec.shape[1]
    n_prof = profile.shape[1]
    carry = np.empty(n_lanes)
    tau0 = np.empty(n_lanes)
    stuck = np.empty(n_lanes)
    side = np.zeros(n_lanes)
    step_loss = np.empty(n_lanes)  # the side friction's loss of this step's sweep, per lane
    izs = np.empty((m, n_lanes))
    for j in range(m):
        for lane in range(n_lanes):
            izs[j, lane] = 1.0 / (za[j, lane] + zb[j, lane] + kv[j, lane])
    max_steps = 0
    for lane in range(n_lanes):
        max_steps = max(max_steps, n_steps[lane])
    step_form = form[0] == WEAKEN_STEP  # one weakening for all lanes (the batch face groups them so)
    uniform = True  # every lane runs every step: the compiler drops the lanes' masks from the sweep
    for lane in range(n_lanes):
        uniform = uniform and n_steps[lane] == max_steps
    for step in range(max_steps):
        # the top drive (node 0): U arriving from node 1
        for lane in range(n_lanes):
            carry[lane] = d_inv[0, lane]  # the D node 1 receives: node 0's, from the last step
            if step >= n_steps[lane]:
                continue
            h = dt[lane]
            uin = u_inv[1, lane]
            w0 = _drive_step(drv[lane], top[lane], w[0, lane], uin, zb[0, lane], h)
            energy[lane, E_DRIVE] += top[lane, WT_TORQUE] * w0 * h
            energy[lane, E_TOP] += drv[lane, WD_C] * w0 * w0 * h
            w[0, lane] = w0
            tau0[lane] = uin + zb[0, lane] * w0
            top[lane, WT_TORQUE_INT] += tau0[lane] * h
            d_inv[0, lane] = uin + 2.0 * zb[0, lane] * w0
            top[lane, WT_ANGLE] += w0 * h
        # interior nodes: massless junctions with side friction, exact stick; written without
        # branches (selects) so that the lanes share the vector registers. The loss is summed
        # per lane inside the sweep: a separate pass over a (nodes, lanes) array of losses cost
        # as much as the sweep itself at 8 lanes (strided reads, one dependency chain per lane)
        for lane in range(n_lanes):
            step_loss[lane] = 0.0
        for j in range(1, n):
            for lane in range(n_lanes):
                act = uniform or step < n_steps[lane]
                din = carry[lane]
                old_d = d_inv[j, lane]
                carry[lane] = old_d
                uin = u_inv[j + 1, lane]
                net = din - uin
                a_ = za[j, lane]
                b_ = zb[j, lane]
                iz = izs[j, lane]
                f_s = fs[j, lane]
                wj_old = w[j, lane]
                d = 1.0 if wj_old > 0.0 else (-1.0 if wj_old < 0.0 else 0.0)
                if step_form:
                    level = f_s if abs(wj_old) < vw[lane] else fk[j, lane]
                else:
                    level = fk[j, lane] + (f_s - fk[j, lane]) * np.exp(-abs(wj_old) / vw[lane])
                slide = (net - d * level) * iz  # sliding on in its direction
                keeps = d * slide > 0.0
                breaks = abs(net) > f_s  # a stuck node, or one whose slide would turn back, breaks loose
                sg = 1.0 if net > 0.0 else -1.0
                wj = slide if keeps else ((net - sg * f_s) * iz if breaks else 0.0)
                step_loss[lane] += (net - (a_ + b_) * wj) * wj if act else 0.0
                w[j, lane] = wj if act else wj_old
                d_inv[j, lane] = uin + 2.0 * b_ * wj if act else old_d
                u_inv[j, lane] = din - 2.0 * a_ * wj if act else u_inv[j, lane]
        for lane in range(n_lanes):
            side[lane] += step_loss[lane] * dt[lane]
        # the bit (node n): D arriving from node n-1
        for lane in range(n_lanes):
            if step >= n_steps[lane]:
                continue
            h = dt[lane]
            din = carry[lane]
            wb_old = w[n, lane]
            wb = _bit_step(
                din,
                wb_old,
                za[n, lane],
                fs[n, lane],
                fk[n, lane],
                kv[n, lane],
                vw[lane],
                form[lane],
                bit[lane],
                p[lane],
                h,
            )
            tau_b = din - za[n, lane] * wb
            # what the pipe's torque and the bit's momentum give up is dissipated at the bit
            energy[lane, E_BIT] += (tau_b * wb - 0.5 * bit[lane, WB_J] * (wb * wb - wb_old * wb_old) / h) * h
            if wb == 0.0:
                top[lane, WT_BIT_STUCK] += h
            w[n, lane] = wb
            u_inv[n, lane] = din - 2.0 * za[n, lane] * wb
            top[lane, WT_BIT_ANGLE] += wb * h
            top[lane, WT_TIME] += h
            if rec_every > 0 and (step + 1) % rec_every == 0:
                r = (step + 1) // rec_every - 1
                if r < n_rec:
                    count = 0.0
                    for j in range(1, m):
                        count += 1.0 if w[j, lane] == 0.0 else 0.0
                    stuck[lane] = count
                    rec[lane, r, R_TIME] = top[lane, WT_TIME]
                    rec[lane, r, R_TOP_SPEED] = w[0, lane]
                    rec[lane, r, R_TOP_TORQUE] = tau0[lane]
                    rec[lane, r, R_DRIVE_TORQUE] = top[lane, WT_TORQUE]
                    rec[lane, r, R_BIT_SPEED] = wb
                    rec[lane, r, R_BIT_TORQUE] = tau_b
                    rec[lane, r, R_STUCK_NODES] = stuck[lane] / n
                if r < n_prof:
                    for j in range(m):
                        profile[lane, r, j] = w[j, lane]
    for lane in range(n_lanes):
        energy[lane, E_SIDE] += side[lane]


@njit(cache=True, error_model="numpy", fastmath=_FAST, parallel=True)
def wave_batch(
    d_inv: np.ndarray,
    u_inv: np.ndarray,
    w: np.ndarray,
    za: np.ndarray,
    zb: np.ndarray,
    fs: np.ndarray,
    fk: np.ndarray,
    kv: np.ndarray,
    vw: np.ndarray,
    form: np.ndarray,
    drv: np.ndarray,
    bit: np.ndarray,
    p: np.ndarray,
    top: np.ndarray,
    energy: np.ndarray,
    dt: np.ndarray,
    n_steps: np.ndarray,
    rec: np.ndarray,
    rec_every: int,
) -> None:
    """Advance groups of wells on every core, group ``g`` (its lanes' arrays at ``[g]``) as :func:`wave_lanes` does."""
    empty = np.empty((w.shape[2], 0, w.shape[1]))
    for g in prange(w.shape[0]):
        wave_lanes(
            d_inv[g],
            u_inv[g],
            w[g],
            za[g],
            zb[g],
            fs[g],
            fk[g],
            kv[g],
            vw[g],
            form[g],
            drv[g],
            bit[g],
            p[g],
            top[g],
            energy[g],
            dt[g],
            n_steps[g],
            rec[g],
            rec_every,
            empty,
        )
