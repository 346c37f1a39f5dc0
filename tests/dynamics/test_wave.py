"""The distributed string's verification list (docs/wave.md repeats it).

Each check sets the characteristic solver against a reference derived here, by hand or with
SciPy, or against the project's own lumped chain: arrival times, natural frequencies,
soft-string torque, the energy balance, grid convergence, and the lumped chain of 100
disks.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml
from scipy.integrate import quad
from scipy.optimize import brentq

from drill_env.dynamics.model import simulate
from drill_env.dynamics.wave import (
    TopDrive,
    discretise,
    first_mode_frequency,
    oscillation_character,
    rest_state,
    rotating_state,
    simulate_well,
    soft_torque,
    stiff_pi,
    summarize_run,
    z_torque,
)
from drill_env.params import ModelParams
from drill_env.well import GRAVITY, PipeSection, Well, load_well, well

DP = PipeSection(name="drill pipe", length=2500.0, outer_diameter=0.127, inner_diameter=0.10861)
NO_FRICTION = dict(cased_static=0.0, cased_kinetic=0.0, open_static=0.0, open_kinetic=0.0, mud_damping=0.0)


def _vertical(length: float = 2500.0, **kw) -> Well:
    sec = PipeSection(name="drill pipe", length=length, outer_diameter=0.127, inner_diameter=0.10861)
    return Well(name="vertical", survey=((0, 0, 0), (length, 0, 0)), sections=(sec,), **{**NO_FRICTION, **kw})


def test_first_arrival_at_the_bit_after_a_step_in_top_speed_takes_l_over_c():
    w = well("well-a").replace(**NO_FRICTION)
    grid = discretise(w, 5.0)
    run = simulate_well(grid, 2.0, TopDrive("step", 1.0, speed_source=True), record_dt=grid.dt)
    arrival = run.t[np.argmax(run.bit_speed > 1e-6)]
    expected = sum(s.length / math.sqrt(s.shear_modulus / s.density) for s in w.sections)
    assert arrival == pytest.approx(expected, rel=0.01)
    # a step reflects at a free end doubled: the bit jumps to twice the top's speed change
    # times the transmission into the BHA, 2 zeta_dp / (zeta_dp + zeta_bha)
    z1, z2 = (s.impedance for s in w.sections)
    assert run.bit_speed[np.argmax(run.bit_speed > 1e-6) + 1] == pytest.approx(2 * 2 * z1 / (z1 + z2), rel=1e-9)


def test_natural_frequency_closed_forms():
    # a uniform string, top fixed, bit free: a quarter wave, c / 4L
    w = _vertical()
    assert first_mode_frequency(w) == pytest.approx(DP.wave_speed / (4 * 2500.0), rel=1e-10)
    # two sections, top fixed: tan(W T1) tan(W T2) = zeta1 / zeta2 (hand-derived from the two
    # sections' standing waves, continuous in angle and torque at the joint)
    a = well("well-a")
    (s1, s2) = a.sections
    t1, t2, z1, z2 = s1.travel_time, s2.travel_time, s1.impedance, s2.impedance
    om = brentq(lambda o: z1 * math.cos(o * t1) * math.cos(o * t2) - z2 * math.sin(o * t1) * math.sin(o * t2), 0.5, 2.0)
    assert first_mode_frequency(a) == pytest.approx(om / (2 * math.pi), rel=1e-10)


def test_first_natural_frequency_of_the_simulated_string_is_the_closed_forms():
    """The bit's ringing after a step, top held by an ideal drive, is at the first mode within 0.2 %."""
    w = well("well-a").replace(**NO_FRICTION)
    grid = discretise(w, 10.0)
    run = simulate_well(grid, 400.0, TopDrive("step", 1.0, speed_source=True), record_dt=0.01)
    y = run.bit_speed - run.bit_speed.mean()
    pad = 16 * y.size
    spec = np.abs(np.fft.rfft(y * np.hanning(y.size), pad))
    k = int(np.argmax(spec[8:])) + 8
    a, b, c = np.log(spec[k - 1 : k + 2])
    f = (k + 0.5 * (a - c) / (a - 2 * b + c)) / (pad * (run.t[1] - run.t[0]))  # whole steps: not 0.01 s
    assert f == pytest.approx(first_mode_frequency(w), rel=0.002)


def test_steady_off_bottom_torque_is_the_soft_string_closed_form():
    """Vertical, a 3 deg/30 m build to 60 deg, a straight 60 deg slant: torque within 2 % of the hand closed form."""
    mu, kick, end_build, bit = 0.3, 500.0, 1100.0, 2000.0
    w = Well(
        name="slant",
        survey=((0, 0, 0), (kick, 0, 0), (end_build, 60, 0), (bit, 60, 0)),
        sections=(PipeSection(name="drill pipe", length=bit, outer_diameter=0.127, inner_diameter=0.10861),),
        cased_static=mu,
        cased_kinetic=mu,
        open_static=mu,
        open_kinetic=mu,
        side_weakening="exponential",
        mud_damping=0.3,
        mud_density=1200.0,
    )
    sec = w.sections[0]
    wb = sec.area * (sec.density - 1200.0) * GRAVITY
    kappa = math.radians(60.0) / (end_build - kick)
    # tension from the bit up: straight slant, then the build's circular arc (inclination kappa (s - kick))
    t_slant_top = wb * math.cos(math.radians(60)) * (bit - end_build)

    def tension(s: float) -> float:
        if s >= end_build:
            return wb * math.cos(math.radians(60)) * (bit - s)
        return t_slant_top + wb / kappa * (math.sin(kappa * (end_build - kick)) - math.sin(kappa * (s - kick)))

    def normal(s: float) -> float:  # the build turns the pipe towards the high side, against its weight
        return abs(tension(s) * kappa - wb * math.sin(kappa * (s - kick)))

    r = sec.outer_diameter / 2
    side = mu * r * (quad(normal, kick, end_build, limit=200)[0] + wb * math.sin(math.radians(60)) * (bit - end_build))
    speed = w.speed_setpoint
    viscous = 0.3 * sec.density * sec.polar_moment * bit * speed
    grid = discretise(w, 10.0)
    run = simulate_well(grid, 150.0, stiff_pi(w), record_dt=0.1)
    assert run.top_speed[-1] == pytest.approx(speed, rel=1e-4)
    assert run.top_torque[-1] == pytest.approx(side + viscous, rel=0.02)
    assert grid.hook_load == pytest.approx(
        wb * (kick + (math.sin(kappa * 600) / kappa) + 0.5 * (bit - end_build)), rel=0.002
    )


def test_energy_balance_closes_over_a_long_run_with_stick_slip():
    w = well("well-a").replace(rpm=40)
    grid = discretise(w)
    run = simulate_well(grid, 300.0, stiff_pi(w), record_dt=0.1)
    assert summarize_run(run, 100.0).stick_fraction > 0.3  # the run sticks and slips
    assert abs(run.energy_residual()) < 0.005


ON_BOTTOM = dict(
    wob=100e3, rpm=40, bit_mu_static=0.06, bit_mu_kinetic=0.03, bit_stribeck=0.5, cased_static=0.22, open_static=0.25
)


def test_stick_slip_converges_as_the_grid_is_refined():
    """Stick fraction within 0.01 and period within 1 % between 10 m and 5 m cells (bit stick-slip on bottom)."""
    w = well("well-a").replace(**ON_BOTTOM)
    coarse = summarize_run(simulate_well(discretise(w, 10.0), 300.0, stiff_pi(w)), 150.0)
    fine = summarize_run(simulate_well(discretise(w, 5.0), 300.0, stiff_pi(w)), 150.0)
    assert 0.05 < coarse.stick_fraction < 0.5
    assert abs(coarse.stick_fraction - fine.stick_fraction) < 0.01
    assert coarse.period == pytest.approx(fine.period, rel=0.01)


def test_off_bottom_stick_slip_needs_static_friction_above_kinetic():
    w = well("well-a").replace(rpm=40)
    flat = w.replace(cased_static=w.cased_kinetic, open_static=w.open_kinetic)
    for case, sticks in ((w, True), (flat, False)):
        s = summarize_run(simulate_well(discretise(case), 200.0, stiff_pi(case)), 100.0)
        assert (s.stick_fraction > 0.3) is sticks
        assert (s.bit_speed_max - s.bit_speed_min > 10.0) is sticks  # swing past 100 rpm, or below 10


def test_the_project_lumped_chain_of_100_disks_matches_the_waves():
    """Off bottom, no side friction: first mode and the response to a ramped step in top speed within 0.5 %."""
    w = _vertical()
    sec = w.sections[0]
    run = simulate_well(discretise(w, 5.0), 8.0, TopDrive("ramp", 1.0, speed_source=True, ramp=1.0), record_dt=0.01)
    segments = 102  # table, 100 pipe disks, collar and bit: 102 springs of equal length
    dx = 2500.0 / segments
    rho_j, gj = sec.density * sec.polar_moment, sec.shear_modulus * sec.polar_moment
    huge = 1e10  # a table this heavy is a speed source; its constant torque, a constant acceleration
    chain = ModelParams(
        name="chain",
        n_pipe=segments - 2,
        J_t=huge,
        J_p=rho_j * dx,
        J_r=rho_j * dx,
        J_b=rho_j * dx / 2,
        k_p=gj / dx,
        k_r=gj / dx,
        k_b=gj / dx,
        c_p=0,
        c_r=0,
        c_b=0,
        c_rt=0,
        c_rb=0,
        wob=0.0,
        drive="torque",
    )
    first = simulate(chain, 1.0, command=huge * 1.0, wob=0.0, time_step=1e-4, record_every=100)
    rest = simulate(chain, 7.0, command=0.0, wob=0.0, initial=first.states[-1], time_step=1e-4, record_every=100)
    t = np.concatenate([first.t, rest.t[1:] + 1.0])
    lumped = np.concatenate([first.bit_speed, rest.bit_speed[1:]])
    waves = np.interp(t, run.t, run.bit_speed)
    assert np.sqrt(np.mean((waves - lumped) ** 2)) < 0.005 * np.sqrt(np.mean(lumped**2))
    # the chain's first mode, top held: its stiffness and mass matrices' lowest eigenvalue
    k = np.zeros((segments, segments))
    for i in range(segments):
        k[i, i] += gj / dx
        if i + 1 < segments:
            k[i, i] += gj / dx
            k[i, i + 1] = k[i + 1, i] = -gj / dx
    m = np.full(segments, rho_j * dx)
    m[-1] /= 2
    f_chain = math.sqrt(np.linalg.eigvalsh(k / np.sqrt(np.outer(m, m)))[0]) / (2 * math.pi)
    assert f_chain == pytest.approx(first_mode_frequency(w), rel=0.005)


def test_rotating_state_is_steady():
    w = well("well-c")
    grid = discretise(w)
    drive = stiff_pi(w)
    run = simulate_well(grid, 5.0, drive, state=rotating_state(grid, w.speed_setpoint, drive))
    assert np.ptp(run.top_torque) < 1e-6 * run.top_torque.mean()
    assert np.allclose(run.bit_speed, w.speed_setpoint)


def test_z_torque_suppresses_the_limit_cycle_the_stiff_controller_sustains():
    w = well("well-a").replace(rpm=40)
    grid = discretise(w)
    cycle = simulate_well(grid, 150.0, stiff_pi(w)).state
    stiff = summarize_run(simulate_well(grid, 200.0, stiff_pi(w), state=cycle), 100.0)
    z = summarize_run(simulate_well(grid, 200.0, z_torque(w), state=cycle), 100.0)
    assert stiff.stick_fraction > 0.3
    assert z.stick_fraction == 0.0 and z.bit_speed_max - z.bit_speed_min < 0.1 * stiff.bit_speed_max


def test_soft_torque_absorbs_the_first_mode():
    """At f_c the tuned drive is a pure damper of 4 zeta: its reflection coefficient is (4 - 1)/(4 + 1), its least."""
    w = well("well-a")
    drive = soft_torque(w)
    z = w.sections[0].impedance

    def reflection(f: float) -> float:
        s = 2j * math.pi * f
        imp = drive.kp + drive.ki / s + w.top_drive_inertia * s
        return abs((imp - z) / (imp + z))

    fc = first_mode_frequency(w)
    assert reflection(fc) == pytest.approx(3 / 5, rel=1e-9)
    assert reflection(0.8 * fc) > reflection(fc) and reflection(1.25 * fc) > reflection(fc)
    assert stiff_pi(w).kp == pytest.approx(100 * z)


def test_shipped_wells_have_the_published_character():
    assert oscillation_character(well("well-a")).kind == "inertia-dominated"
    assert oscillation_character(well("well-c")).kind == "stick-dominated"
    # Well A: the 60 deg section is 1000 m from the kick-off at 1500 m to the bit at 2500 m
    a = well("well-a")
    assert a.depth == 2500.0 and a.survey[1] == (1500.0, 0.0, 0.0) and a.survey[2][1] == 60.0


def test_well_bad_input_names_the_field(tmp_path):
    base = well("well-a").to_dict()
    cases = {
        "gap": ({**base, "sections": [{**base["sections"][0], "length": 2000.0}, base["sections"][1]]}, "leave a gap"),
        "inclination": ({**base, "survey": [[0, 0, 0], [1500, -5, 0], [2500, 60, 0]]}, "survey[1] inclination"),
        "long": ({**base, "sections": [{**base["sections"][0], "length": 3000.0}]}, "sections[drill pipe].length"),
        "order": ({**base, "survey": [[0, 0, 0], [1500, 0, 0], [1400, 60, 0]]}, "survey[2] measured depth"),
        "diameter": (
            {**base, "sections": [{**base["sections"][0], "inner_diameter": 0.2}, base["sections"][1]]},
            "inner_diameter",
        ),
    }
    for name, (data, needle) in cases.items():
        path = tmp_path / f"{name}.yaml"
        path.write_text(yaml.safe_dump(data))
        with pytest.raises(ValueError) as info:
            load_well(path)
        assert needle in str(info.value) and "\n" not in str(info.value), name
    with pytest.warns(UserWarning, match="grid-convergence check"):
        discretise(well("well-a"), 25.0)
    with pytest.raises(ValueError, match="cell_size"):
        discretise(well("well-a"), 0.0)


def test_rest_state_stays_at_rest_without_drive():
    grid = discretise(well("well-a"))
    run = simulate_well(grid, 2.0, TopDrive("off", 0.0), state=rest_state(grid))
    assert np.all(run.bit_speed == 0.0) and np.all(run.top_speed == 0.0)


def test_a_batch_runs_each_well_as_it_runs_alone():
    """Lanes with their own steps (a stiffer string steps faster), in SIMD groups and padding, bit for bit."""
    from drill_env.dynamics.wave import WellBatch

    base = well("well-a").replace(rpm=40)
    stiffer = base.replace(
        sections=tuple(s.__class__(**{**s.__dict__, "shear_modulus": 1.1 * s.shear_modulus}) for s in base.sections)
    )
    wells = [base, stiffer, base.replace(rpm=55), base.replace(open_static=0.5)] * 3  # 12 lanes: two groups of 8
    grids = [discretise(w) for w in wells]
    assert grids[0].n == grids[1].n and grids[0].dt != grids[1].dt
    batch = WellBatch(grids, [stiff_pi(w) for w in wells])
    out = batch.advance(20.0)
    for i in (0, 1, 2, 3, 11):
        alone = simulate_well(grids[i], 20.0, stiff_pi(wells[i]), record_dt=1.0)
        assert out[i, 4] == alone.state.speed[-1]
        assert np.array_equal(batch.d_inv[i // 8, :, i % 8], alone.state.d_inv)


def test_stick_slip_map_finds_the_stiff_pi_limit_cycle_and_rotation():
    from drill_env.dynamics.wave_map import wave_map

    m = wave_map(well("well-a"), np.array([40.0, 80.0]), np.array([1.0]), t_end=120.0, window=30.0)
    assert m.stick_fraction.shape == (1, 2)
    assert m.stick_fraction[0, 0] > 0.3 and m.stick_fraction[0, 1] == 0.0  # 40 rpm sticks, 80 rpm turns
    assert m.starts("stick-slip") == [(40.0, 1.0)]
    assert (80.0, 1.0) in m.starts("rotation") + m.starts("torsional")  # turning, perhaps still ringing
    with pytest.raises(ValueError, match="axis"):
        wave_map(well("well-a"), np.array([40.0]), np.array([1.0]), axis="depth")
