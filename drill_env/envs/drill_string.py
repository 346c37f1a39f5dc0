"""The field-scale drill-string environment."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from drill_env.envs.config import EnvConfig, env_config
from drill_env.envs.core import DrillBatch

__all__ = ["DrillStringEnv"]


class DrillStringEnv(gym.Env):
    """
    ## Description

    Torsional stick–slip of a drill-string: rotary table (a DC top drive), drill-pipe,
    drill-collar and bit on rock with velocity-weakening dry friction (Liu et al.,
    *Nonlinear Dynamics* 90, 2017). Between 27.20 and 29.90 kN of weight on bit (WOB) the
    string has three stable states: constant rotation (S1), stick–slip (S2) and permanent
    sticking (S3). Episodes start in stick–slip or sticking at a target WOB inside that
    window; the agent steers the string to constant rotation at the target, e.g. by moving
    WOB out of the window and back, or by shaping the drive voltage.

    ## Action Space

    `Box(-1, 1, (2,), float32)`:

    | index | action | maps to, with `u = sign(a) abs(a)^action_exponent` |
    |---|---|---|
    | 0 | drive command | armature voltage `V_nom (1 + drive_span u0)`, `V_nom` = 647.5 V, `drive_span` = 0.3 |
    | 1 | WOB command | `wob_target + wob_span u1` N (`wob_span` = 8000), clipped to `[0, wob_max]` |

    `action_exponent` = 3: fine resolution near the target (a1 = 0.1 moves WOB by 8 N),
    the full span at the ends (a1 = -0.7 leaves the window from its top).

    The WOB reaches the bit through the hook: a first-order lag (`wob_lag` = 1 s) and a
    rate limit (`wob_rate_limit` = 2000 N/s). Non-finite actions raise `ValueError`;
    finite out-of-range actions are clipped and counted (`info["clipped_actions"]`).

    ## Observation Space

    `Box(float32)` with finite bounds (readings saturate at them):

    | index | observation | unit | min | max |
    |---|---|---|---|---|
    | 0 | top (table) speed, encoder counts over the control period | rad/s | -20 | 20 |
    | 1 | bottom (bit) speed, encoder (absent with `surface_only=True`) | rad/s | -20 | 20 |
    | 2 | motor current, with sensor noise | A | -2000 | 2000 |
    | 3 | measured WOB (hook load, with noise) | N | 0 | 60000 |
    | 4 | target WOB of the episode | N | 0 | 60000 |
    | 5 | target bit speed: constant rotation at the target WOB and nominal drive | rad/s | 0 | 20 |
    | 6 | previous drive action | - | -1 | 1 |
    | 7 | previous WOB action | - | -1 | 1 |
    | 8 | twist between the top and bottom encoders (only with `twist_observation=True`) | rad | -200 | 200 |
    | +1 | bit speed estimated from the surface readings (only with `observer=True`) | rad/s | -20 | 20 |
    | +2 | twist (top less bit angle) estimated from them (only with `observer=True`) | rad | -200 | 200 |
    | +1 | episode's integral of the top-speed error `(w_top - w*) / w*` (`error_integrals=True`) | s | -10 | 10 |
    | +2 | episode's integral of the WOB error `(W - W*) / W*` (`error_integrals=True`) | s | -10 | 10 |

    Measurements 0-3 (and 8) carry the model's `measurement_delay` (whole control periods).
    Entry 8 is the difference of the two encoders' counted angles: the string's total
    twist, which a rig with both encoders reads for free; without the bit encoder
    (`surface_only=True`) it is absent too. The two estimates (`observer=True`, see
    `drill_env.envs.observer`) come last: a Kalman-corrected run of the env's model on the
    top speed and motor current readings, as old as the readings.
    The two error integrals (`error_integrals=True`) come after them: the running sums of
    the period's relative errors of the readings times `dt`, from 0 at reset, held within
    +-10 s. A policy without memory can act on them as a PI controller's integral term
    does, to remove the offset a plant unlike its model leaves.

    ## Rewards

    Per control period `dt` (0.25 s), with `f_stick` the fraction of `dt` the bit was
    stuck, `W` the WOB, `W*` the target, `w` the mean bit speed over `dt`, `w*` the
    constant-rotation speed at `W*` and nominal voltage, and `a` the action:

        r = - k_stick f_stick
            - k_wob |W - W*| / W*
            - k_speed |w - w*| / w*
            + k_rop min(max(W w, 0) / (W* w*), 1)
            - k_effort |a - a_prev|^2
            + k_on (1 - f_stick) exp(-(|W - W*| / (0.02 W*))^2 - (|w - w*| / (0.05 w*))^2)

    Defaults `k_stick = 2, k_wob = 2, k_speed = 1, k_rop = 1, k_effort = 0.05, k_on = 1`
    (YAML `reward:`). The last term is a bump as wide as the success tolerances (WOB
    within 2 %, speed within 5 %): the linear terms alone left trained policies a few
    per cent off target. Lifting the bit off the rock is no way out: it costs WOB tracking and
    rate of penetration; over-driving is no way up: the rate-of-penetration term is
    capped at its target and the speed term charges for the excess. Every term is in
    `info` (`reward_stick`, `reward_wob_tracking`, `reward_bit_speed_tracking`,
    `reward_rop`, `reward_effort`, `reward_on_target`).

    ## Starting State

    Sampled from the attractor library of the env's own model (continuation,
    `drill_env/data/attractors-field-dc-motor.json`): a target WOB in the window and a
    state on S1, S2 (random phase) or S3 there. `reset(options=...)` accepts `wob`
    (target, N), `attractor` (`"S1"`, `"S2"`, `"S3"`, `"random"`), `level` (curriculum
    0-4: 0 = stick–slip near the window's lower edge, 3 = S2 and S3 across the window,
    4 = half permanent sticking deep in it, half level 3)
    and `params` (model parameters, exact values or `[lo, hi]` ranges drawn per episode,
    for domain randomisation). Without options the env's `curriculum_level` is used.

    ## The model being wrong

    `reset(options={"plant": {...}})` simulates a string whose parameters differ from the
    model (absolute values), while the references (target bit speed, nominal drive) stay
    the model's: what a controller designed on the model believes. The config field
    `plant_spread` (`"mismatch"` or `{field: relative half-width}`) draws such a plant at
    every reset, for training with domain randomisation; `"mismatch"` is stiffnesses and
    inertias +-10 %, dampings +-20 %, friction coefficients +-3 %, Stribeck decay +-10 %.
    `reset(options={"drift": {...}})` changes the episode as it runs: both bit friction
    coefficients scale to `friction_scale` from `friction_time` (a step, or a linear ramp
    over `friction_ramp` s), and the target WOB moves to `wob` at `wob_time` (the
    references follow). `info["friction_scale"]` is the rock's factor at each step;
    `drill_env.envs.tiers` draws these, and `python -m agents.evaluate --tier` uses them.

    ## Episode End

    No termination. The env truncates itself after `episode_seconds` (300 s, 1200 steps
    of `control_period` = 0.25 s; `env.unwrapped.max_episode_steps`): the episode follows
    the config, so `control_period=0.5` gives 300 s in 600 steps. The registration sets no
    `max_episode_steps`, so no `TimeLimit` wrapper can cut it differently.

    ## Arguments

    `gym.make("drill_env/DrillString-v0", config=None, preset=None, model_config=None,
    overrides=None, **changes)`: `config` is an env YAML (default the shipped
    `drill_string.yaml`), `preset`/`model_config` replace the model, `overrides` changes
    model parameters (dict or `NAME=VALUE` list), other keywords change `EnvConfig`
    fields (`surface_only=True`, `curriculum_level=2`, `control_period=0.5`, ...).
    `render_mode="rgb_array"` draws the string and recent speed traces.

    ## Vectorized environment

    `gym.make_vec("drill_env/DrillString-v0", num_envs=256)` gives the native
    `DrillStringVectorEnv` (one parallel numba call per step, next-step autoreset);
    `drill_env.envs.SB3VecEnv` is the same batch for Stable-Baselines3.

    ## Version History

    * v0: initial release.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}
    family = "DrillString"

    def __init__(
        self,
        config: str | None = None,
        preset: str | None = None,
        model_config: str | None = None,
        overrides: dict[str, Any] | list[str] | None = None,
        render_mode: str | None = None,
        env_config_obj: EnvConfig | None = None,
        **changes: Any,
    ) -> None:
        cfg = env_config_obj or env_config(
            self.family, config=config, preset_name=preset, model_config=model_config, overrides=overrides, **changes
        )
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode = {render_mode!r} is not supported: allowed {self.metadata['render_modes']}")
        self.cfg = cfg
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": int(round(1.0 / cfg.control_period))}
        self.batch = DrillBatch(cfg, 1)
        self.max_episode_steps = cfg.max_episode_steps  # the env truncates itself here
        self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.observation_space = spaces.Box(self.batch.obs_low, self.batch.obs_high, dtype=np.float32)
        self._trace: list[np.ndarray] = []

    @property
    def np_random(self) -> np.random.Generator:
        """The env's generator, in the state per-step sensor-noise draws would leave it."""
        if "batch" in self.__dict__:
            self.batch.release_rng(0)  # the batch draws noise in blocks
        return super().np_random

    @np_random.setter
    def np_random(self, value: np.random.Generator) -> None:
        if "batch" in self.__dict__:
            self.batch.release_rng(0)
        gym.Env.np_random.fset(self, value)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        """Start an episode (see Starting State)."""
        super().reset(seed=seed)
        self.batch.reset_index(0, self.np_random, options)
        self._trace = []
        info = {
            "wob_target": float(self.batch.target_wob[0]),
            "bit_speed_target": float(self.batch.target_speed[0]),
            "stuck": bool(self.batch.modes[0] == 0),
            "attractor": str(self.batch.start_attractor[0]),
            "friction_scale": 1.0,
        }
        if self.batch.drift[0] is not None:
            info["drift"] = {k: v for k, v in self.batch.drift[0].items() if k != "wob_moved"}
        return self.batch.observation(0), info

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        """Advance one control period."""
        obs, reward, info = self.batch.step_one(action)
        if self.render_mode is not None:
            z = self.batch.states[0]
            self._trace.append(np.array([z[0], z[self.batch.index.bit_speed]]))
            self._trace = self._trace[-240:]
        truncated = bool(self.batch.steps[0] >= self.max_episode_steps)
        return obs, reward, False, truncated, info

    def render(self) -> np.ndarray | None:
        """An RGB picture of the string and its recent speeds (``render_mode="rgb_array"``)."""
        if self.render_mode is None:
            return None
        from drill_env.envs.render import render_string

        return render_string(self.batch, 0, np.array(self._trace) if self._trace else np.zeros((0, 2)))


def _scalar(v: Any) -> Any:
    if isinstance(v, np.bool_):
        return bool(v)
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.floating):
        return float(v)
    return v
