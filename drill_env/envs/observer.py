"""A model-based observer of the bit from the surface readings, as observation entries.

With ``observer=True`` an env appends two estimates to its observation:

* ``bit_speed_estimate``: the bit speed (rad/s);
* ``twist_estimate``: the top's angle less the bit's (rad), the quantity ``shaft_twist``
  reads where a rig has a bit encoder.

Both come from the readings a rig in the field has: the top encoder's speed and the motor
current, never the bit encoder. The observer runs the env's **model** (``cfg.model``, not
the plant an episode draws) through the project's own hybrid simulator under the applied
voltage and the measured WOB, so it knows when the bit sticks. Each control step it
corrects the prediction with the steady-state Kalman gain of the sliding linearisation
about the episode's target rotation; a stuck bit's estimated speed stays 0. This is what a
control engineer would hand a policy: the state that a memoryless policy cannot infer from
a few readings. The ``lqr-observer`` baseline uses the same estimate to drive an LQR.

Readings ``measurement_delay`` old are estimated at their own time: the estimates are
as old as the readings beside them, and the observer replays the controls of the delay.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from drill_env.dynamics import kernels as K
from drill_env.dynamics.equilibria import drive_command_for_rotation
from drill_env.dynamics.estimation import kalman_gain, linear_states, linearise_rig
from drill_env.dynamics.model import batch_kernel, equilibrium_state, initial_state, pack

__all__ = ["BitObserver", "OBSERVER_NAMES", "OBSERVER_SPEED_SPREAD"]

OBSERVER_NAMES = ("bit_speed_estimate", "twist_estimate")
"""The observation entries the observer appends, in order."""

OBSERVER_SPEED_SPREAD = 0.01
"""Process noise of the Kalman gain: each body's predicted speed is off by this fraction of the target per step."""

_AT_REST = 0.05  # rad/s: a first top-speed reading below this starts the estimate at rest, stuck


class BitObserver:
    """Estimates of every string of a batch (see the module docstring).

    ``batch`` is the env's :class:`~drill_env.envs.core.DrillBatch`; the observer reads its
    readings (``history``), targets and applied controls, and writes its own columns of the
    batch's observation buffer.
    """

    def __init__(self, batch: Any) -> None:
        cfg = batch.cfg
        if cfg.model.drive != "dc_motor":
            raise ValueError(
                f"observer = True needs drive = 'dc_motor' (it reads the motor current), not {cfg.model.drive!r}"
            )
        self.batch = batch
        self.model = batch.base  # the env's model at the env's step: what a controller knows
        self.index = batch.index
        n = batch.n
        self.keep = linear_states(self.index, self.model.memory)  # every state but the table angle
        self.c = np.zeros((2, len(self.keep)))  # the readings: top speed and motor current
        self.c[0, self.index.table_speed] = 1.0
        self.c[1, self.index.current] = 1.0
        res = 2.0 * np.pi / (self.model.encoder_cpr * cfg.control_period)  # speed from counts per period
        self.meas_std = np.array([res, max(self.model.current_noise_std, 1e-3)])
        self.packed = np.tile(pack(self.model), (n, 1))
        self.z = np.tile(initial_state(self.model), (n, 1))
        self.modes = np.full(n, K.STICK, dtype=np.int64)
        self._stats = np.zeros((n, 3))  # the kernel's counters (unused here)
        self._kernel = batch_kernel(n, self.model.n_disks)
        self.gains = np.zeros((n, len(self.keep), 2))
        self.delay = cfg.delay_steps
        self.controls = np.zeros((n, self.delay + 1, 2))  # the controls since the readings' time
        self.age = np.zeros(n, dtype=np.int64)  # control steps into the episode
        self.columns = [batch.obs_names.index(name) for name in OBSERVER_NAMES]
        self._gain_cache: dict[tuple[float, float], np.ndarray] = {}

    # -- episodes ------------------------------------------------------------------------
    def reset(self, i: int) -> None:
        """Start string ``i``'s estimate from its first readings (call after the batch's reset)."""
        b = self.batch
        wob, speed = float(b.target_wob[i]), float(b.target_speed[i])
        self.gains[i] = self._gain(wob, speed)
        top = float(b.history[i, 0, 0])
        if top > _AT_REST:
            # turning: the steady rotation at the reading's speed, the readings pull it in
            self.z[i] = equilibrium_state(self.model, top, float(b.history[i, 0, 3]))
            self.modes[i] = K.SLIP
        else:
            self.z[i] = initial_state(self.model)
            self.modes[i] = K.STICK
        self.z[i, self.index.current] = float(b.history[i, 0, 2])
        self.controls[i] = 0.0
        self.age[i] = 0
        self._write(np.array([i]))

    def _gain(self, wob: float, speed: float) -> np.ndarray:
        key = (round(wob, 6), round(speed, 6))
        if key not in self._gain_cache:
            try:
                volts = drive_command_for_rotation(self.model, wob, speed)
                lin = linearise_rig(self.model, wob, speed, volts, self.batch.cfg.control_period)
                gain = kalman_gain(lin, self.c, self.meas_std, OBSERVER_SPEED_SPREAD * max(speed, 1e-3))
            except (ValueError, np.linalg.LinAlgError):
                # no rotation to linearise about (a target the drive cannot hold): predict only
                gain = np.zeros((len(self.keep), 2))
            self._gain_cache[key] = gain
        return self._gain_cache[key]

    # -- steps -----------------------------------------------------------------------------
    def update(self, rows: np.ndarray) -> None:
        """After the batch stepped ``rows``: predict over the readings' period, correct, write."""
        b = self.batch
        # the control applied this step, and the one the readings' period saw (delay steps ago)
        self.controls[rows, :-1] = self.controls[rows, 1:]
        self.controls[rows, -1, 0] = b.ctrls[rows, 0]
        self.controls[rows, -1, 1] = b.history[rows, -1, 3]  # the WOB load cell's latest reading
        self.age[rows] += 1
        due = rows[self.age[rows] > self.delay]  # the readings have moved on by one period
        cfg = b.cfg
        if len(due) == b.n:
            # every string (the usual step): advance the estimates in place, no gathering
            ctrls = np.ascontiguousarray(self.controls[:, 0])
            self._kernel(self.z, self.modes, self.packed, ctrls, cfg.time_step, cfg.substeps, self._stats)
        elif len(due):
            z, modes = self.z[due], self.modes[due]
            ctrls = np.ascontiguousarray(self.controls[due, 0])
            batch_kernel(len(due), self.model.n_disks)(
                z, modes, self.packed[due], ctrls, cfg.time_step, cfg.substeps, self._stats[: len(due)]
            )
            self.z[due], self.modes[due] = z, modes
        self._correct(rows)
        self._write(rows)

    def _correct(self, rows: np.ndarray) -> None:
        b, idx = self.batch, self.index
        y = np.stack([b.history[rows, 0, 0], b.history[rows, 0, 2]], axis=1)
        x = self.z[rows][:, self.keep]
        innovation = y - x @ self.c.T
        x = x + np.einsum("nij,nj->ni", self.gains[rows], innovation)
        stuck = self.modes[rows] == K.STICK
        x[stuck, idx.bit_speed] = 0.0  # a stuck bit does not turn, whatever the correction says
        bad = ~np.all(np.isfinite(x), axis=1) | (np.abs(x[:, idx.speeds()]).max(axis=1) > 10.0 * b.cfg.speed_bound)
        for k in np.flatnonzero(bad).tolist():
            # the model left the plant behind (a plant far from the model): restart from the
            # steady rotation at the reading's speed
            i = int(rows[k])
            self.z[i] = equilibrium_state(self.model, max(float(y[k, 0]), 0.0), float(b.history[i, 0, 3]))
            self.modes[i] = K.SLIP
            x[k] = self.z[i, self.keep]
        self.z[rows[:, None], self.keep[None, :]] = x

    def _write(self, rows: np.ndarray) -> None:
        b, idx = self.batch, self.index
        z = self.z[rows]
        values = (z[:, idx.bit_speed], -z[:, idx.twists()].sum(axis=1))  # top angle - bit angle
        for col, v in zip(self.columns, values, strict=True):
            b._obs[rows, col] = np.clip(v, b.obs_low[col], b.obs_high[col]).astype(np.float32)
