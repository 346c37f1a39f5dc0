"""Constant-rotation equilibria of the whole string, with the kernels' own friction law.

At constant rotation every disk turns at the same speed ``w`` and the table torque
balances the viscous losses and the bit's sliding torque:
``u(w) = (c_rt + c_rb) w + R_b W mu_b(w)``, where a WOB that answers the bit bears
``W = W_set + gain T`` (:meth:`~drill_env.params.ModelParams.bit_torque_at`). The solvers here find ``w`` for a drive
command, the command for a speed, and the field preset's DC-drive voltage.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from drill_env.dynamics import bit
from drill_env.params import ModelParams

__all__ = [
    "drive_torque_at",
    "drive_torque_line",
    "constant_rotation_speeds",
    "constant_rotation_speed",
    "drive_command_for_rotation",
    "field_top_drive_voltage",
]


def drive_torque_line(p: ModelParams, command: float | None = None) -> tuple[float, float]:
    """The drive's table torque at constant speed ``w``: ``u(w) = u0 - c_drive w``; returns ``(u0, c_drive)``.

    A torque drive gives ``u0 = command``; the DC motor at (saturated) voltage ``V`` gives
    ``u0 = N K_t V / R`` and the back-EMF damping ``c_drive = N^2 K_t K_e / R``.
    """
    command = p.drive_command if command is None else command
    if p.drive == "dc_motor":
        gain = p.gear_ratio * p.torque_constant / p.armature_resistance
        volts = min(max(command, -p.voltage_max), p.voltage_max)
        return gain * volts, gain * p.emf_constant * p.gear_ratio
    return command, 0.0


def drive_torque_at(p: ModelParams, speed: float, command: float | None = None) -> float:
    """The drive's table torque at constant speed ``speed``: the line, within a current limit's ``+- N K_t i_max``.

    :func:`drive_torque_line`'s ``u0 - c_drive w``; with ``current_limit`` the amplifier
    holds the current at the limit wherever the line would draw more, so the torque-speed
    curve is flat at :attr:`~drill_env.params.ModelParams.torque_limit` near stall.
    """
    u0, c_drive = drive_torque_line(p, command)
    line = u0 - c_drive * speed
    if p.current_limit > 0.0:
        limit = p.torque_limit
        return min(max(line, -limit), limit)
    return line


def _net_drive(p: ModelParams, w: float, u0: float, c_total: float, command: float | None = None) -> float:
    """The drive's torque at constant speed ``w`` less the table's and bit's viscous losses.

    ``u0`` and ``c_total`` are :func:`drive_torque_line`'s stall torque and its damping plus
    ``c_rt + c_rb``; without a current limit the line is ``u0 - c_total w`` as one product
    (the equilibria as they were computed, bit for bit), with one the curve of
    :func:`drive_torque_at`.
    """
    if p.current_limit > 0.0:
        return drive_torque_at(p, w, command) - (p.c_rt + p.c_rb) * w
    return u0 - c_total * w


def constant_rotation_speeds(p: ModelParams) -> list[float]:
    """Every constant-rotation speed > 0 at the nominal WOB and command: all roots, slowest first.

    The torque balance can have up to three roots (the fold of equilibria);
    :func:`constant_rotation_speed` returns the fastest.
    """
    u0, c_drive = drive_torque_line(p)
    c_total = p.c_rt + p.c_rb + c_drive
    top = u0 / c_total
    if top <= 0:
        return []

    def balance(w: float) -> float:
        return _net_drive(p, w, u0, c_total) - bit.bit_torque_at(p, bit.friction_coefficient(p, w), p.wob)

    grid = np.linspace(top * 1e-9, top, 2001)
    vals = np.array([balance(w) for w in grid])
    roots = []
    for i in np.nonzero(np.sign(vals[:-1]) * np.sign(vals[1:]) <= 0)[0]:
        if vals[i] == 0.0:
            roots.append(float(grid[i]))
        elif vals[i + 1] != 0.0:
            roots.append(float(brentq(balance, grid[i], grid[i + 1], xtol=1e-14)))
    return sorted(set(roots))


def constant_rotation_speed(p: ModelParams, wob: float | None = None, command: float | None = None) -> float:
    """Fastest constant-rotation equilibrium speed (rad/s) of the whole string.

    Solves ``u(w) = (c_rt + c_rb) w + T_SL(w)``, where ``u`` is the constant table torque
    or, for the DC motor at armature voltage ``V``, ``u(w) = N K_t (V - K_e N w) / R``
    (within its current limit's torque, :func:`drive_torque_at`).
    There may be up to three roots (the fold of equilibria); this is the upper one.
    Raises ``ValueError`` when the drive cannot sustain rotation.
    """
    wob = p.wob if wob is None else wob
    command = p.drive_command if command is None else command
    u0, c_drive = drive_torque_line(p, command)
    c_total = p.c_rt + p.c_rb + c_drive

    def residual(w: float) -> float:
        return _net_drive(p, w, u0, c_total, command) - bit.bit_torque_at(p, bit.friction_coefficient(p, w), wob)

    hi = max(u0 / c_total, 0.0)
    if hi <= 0.0 or residual(0.0) < 0.0 and all(residual(hi * k / 400) < 0.0 for k in range(401)):
        raise ValueError(f"no constant-rotation equilibrium at wob={wob} N and drive command={command}")
    # residual(hi) < 0 and it is positive just below the upper root: scan down, then bisect
    lo = hi
    step = hi / 400.0
    while residual(lo) < 0.0:
        lo -= step
    hi = lo + step
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid == lo or mid == hi:
            # the bracket is two adjacent floats: every further halving returns this midpoint
            return mid
        if residual(mid) > 0.0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def drive_command_for_rotation(p: ModelParams, wob: float, speed: float) -> float:
    """Drive command (V for the DC motor, N m for the torque drive) that holds ``speed``.

    The inverse of :func:`constant_rotation_speed`: at constant rotation the table
    delivers ``(c_rt + c_rb) w + T_SL(w)``; the DC motor needs ``V = R i + K_e N w`` for it.
    """
    torque = (p.c_rt + p.c_rb) * speed + bit.bit_torque_at(p, bit.friction_coefficient(p, speed), wob)
    if p.drive == "torque":
        return torque
    if abs(torque) > p.torque_limit:
        raise ValueError(
            f"speed = {speed:g} rad/s at wob = {wob:g} N needs {torque:.4g} N m from the drive, above its current "
            f"limit's {p.torque_limit:.4g} N m (current_limit = {p.current_limit:g} A): allowed a speed and WOB "
            "whose torque is within the limit"
        )
    return p.armature_resistance * torque / (p.gear_ratio * p.torque_constant) + p.emf_constant * p.gear_ratio * speed


def field_top_drive_voltage(p: ModelParams, wob: float = 3.0e4, torque: float = 3200.0) -> float:
    """Armature voltage at which the DC drive delivers ``torque`` at the equilibrium speed.

    At steady state ``i = u / (N K_t)`` and ``V = R i + K_e N w``, where ``w`` is the
    paper's constant-rotation equilibrium speed for constant torque ``u`` at ``wob``.
    """
    w = constant_rotation_speed(p.replace(drive="torque"), wob, torque)
    current = torque / (p.gear_ratio * p.torque_constant)
    return p.armature_resistance * current + p.emf_constant * p.gear_ratio * w
