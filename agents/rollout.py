"""Episodes played: one env, or a native vector env's batch stepped together, recorded as traces with their metrics."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from agents.baselines import make_controller
from agents.metrics import EpisodeTrace, episode_metrics

__all__ = ["TRACE_KEYS", "FrameStack", "episode_starts", "run_episode", "run_episodes"]


class FrameStack:
    """The last ``frames`` (normalised) observations of each of ``n`` envs, oldest first.

    Zeros before an episode's first observation: what SB3's ``VecFrameStack`` feeds a
    policy trained with ``frame_stack: frames``.
    """

    def __init__(self, n: int, frames: int, obs_dim: int) -> None:
        self.stack = np.zeros((n, frames * obs_dim), dtype=np.float32)
        self.obs_dim = obs_dim

    def push(self, obs: np.ndarray) -> np.ndarray:
        """Add one observation per env, ``(n, obs_dim)``; returns the stacks."""
        self.stack = np.roll(self.stack, -self.obs_dim, axis=1)
        self.stack[:, -self.obs_dim :] = obs
        return self.stack.copy()


# what an evaluation records at each step (arrays of shape (steps, envs))
TRACE_KEYS = (
    "stick", "bit", "top", "wob", "wob_target", "rop", "power", "reward", "current", "a0", "a1", "bit_angle", "fric",
)  # fmt: skip


_TRACE_INFO = {
    "stick": "stick_fraction",
    "bit": "mean_bit_speed",
    "wob": "wob",
    "wob_target": "wob_target",
    "rop": "rop_proxy",
    "fric": "friction_scale",
}


def _record_step(
    rec: dict[str, np.ndarray], t: int, batch: Any, info: dict[str, Any], action: Any, reward: Any
) -> None:
    """Row ``t`` of the trace after a step of ``batch`` (a single env's info holds scalars, a vector env's arrays)."""
    if hasattr(batch, "trace_channels"):  # an engine that says what its state gives (the wave tier)
        for key in ("stick", "bit", "wob", "wob_target", "rop", "fric"):
            rec[key][t] = info[_TRACE_INFO[key]]
        for key, value in batch.trace_channels(info).items():
            rec[key][t] = value
        rec["reward"][t] = reward
        a = np.clip(np.asarray(action, dtype=np.float64).reshape(batch.n, -1), -1, 1)
        rec["a0"][t] = a[:, 0]
        rec["a1"][t] = a[:, 1] if a.shape[1] > 1 else 0.0
        return
    idx = batch.index
    z = batch.states
    rec["stick"][t] = info["stick_fraction"]
    rec["bit"][t] = info["mean_bit_speed"]
    rec["top"][t] = z[:, 0]
    rec["wob"][t] = info["wob"]
    rec["wob_target"][t] = info["wob_target"]
    rec["rop"][t] = info["rop_proxy"]
    current = z[:, idx.current]
    rec["power"][t] = info["drive_command"] * current if batch.cfg.model.drive == "dc_motor" else 0.0
    rec["reward"][t] = reward
    rec["current"][t] = current
    a = np.clip(np.asarray(action, dtype=np.float64).reshape(batch.n, 2), -1, 1)
    rec["a0"][t], rec["a1"][t] = a[:, 0], a[:, 1]
    rec["bit_angle"][t] = z[:, idx.table_angle] + z[:, idx.twists()].sum(axis=1)
    rec["fric"][t] = info["friction_scale"]


def run_episode(
    env: gym.Env, policy: Any, seed: int, options: dict[str, Any], norm: Any = None, frame_stack: int = 1
) -> dict[str, Any]:
    """One episode; returns metrics and the trace arrays for plotting."""
    obs, info = env.reset(seed=seed, options=options)
    base = env.unwrapped
    stack = FrameStack(1, frame_stack, len(obs))
    if hasattr(policy, "reset"):
        policy.reset()
    rec = {k: np.zeros((base.max_episode_steps, 1)) for k in TRACE_KEYS}
    t, done = 0, False
    state, start = None, np.array([True])  # recurrent policies carry a hidden state
    while not done:
        o = obs if norm is None else norm.normalize_obs(obs[None, :])[0]
        if frame_stack > 1:
            o = stack.push(o[None, :])[0]
        action, state = policy.predict(o, state=state, episode_start=start, deterministic=True)
        start = np.array([False])
        obs, reward, term, trunc, info = env.step(action)
        done = term or trunc
        _record_step(rec, t, base.batch, info, action, reward)
        t += 1
    arrays = {k: v[:t, 0].copy() for k, v in rec.items()}
    batch = base.batch
    cfg = base.cfg
    return _episode_result(
        arrays, cfg.control_period, batch.target_wob[0], batch.target_speed[0], options, seed, cfg.success_tail_seconds
    )


def _episode_result(
    arrays: dict[str, np.ndarray],
    dt: float,
    wob_target: float,
    speed_target: float,
    options: dict,
    seed: int,
    tail_s: float = 30.0,
) -> dict[str, Any]:
    """Metrics of one recorded episode, judged against the targets it ended with over its last ``tail_s``."""
    trace = EpisodeTrace(
        dt=dt,
        stick_fraction=arrays["stick"],
        bit_speed=arrays["bit"],
        top_speed=arrays["top"],
        wob=arrays["wob"],
        wob_target=float(wob_target),
        bit_speed_target=float(speed_target),
        rop_proxy=arrays["rop"],
        power=arrays["power"],
        reward=arrays["reward"],
    )
    return {
        "metrics": episode_metrics(trace, tail_s),
        "options": options,
        "seed": seed,
        "trace": arrays,
    }


def episode_starts(env: gym.Env, episodes: int, seed: int) -> list[dict[str, Any]]:
    """The fixed evaluation starts: reset options for each episode, from ``seed``.

    With an attractor library: S2 and S3 alternately at target WOBs drawn across the
    multistable window (5-95 %). Without one (the rig): from rest with the bit stuck, at
    the config's WOB levels in turn, as the paper's tests start.
    """
    base = env.unwrapped
    if hasattr(base.batch, "evaluation_starts"):  # an engine with starts of its own (the wave tier)
        return base.batch.evaluation_starts(episodes, seed)
    lib = base.batch.library
    if lib is None:
        levels = base.cfg.wob_levels or (base.cfg.model.wob,)
        return [{"attractor": "S3", "wob": float(levels[k % len(levels)])} for k in range(episodes)]
    rng = np.random.default_rng(seed)
    lo, hi = lib.window
    return [
        {"attractor": "S2" if k % 2 == 0 else "S3", "wob": float(lo + (hi - lo) * rng.uniform(0.05, 0.95))}
        for k in range(episodes)
    ]


def run_episodes(
    venv: Any,
    policy: Any,
    seed: int,
    options: list[dict[str, Any]],
    norm: Any = None,
    frame_stack: int = 1,
    controller: str | None = None,
    residual: tuple[str, float] | None = None,
) -> list[dict[str, Any]]:
    """Episode ``k`` of ``options`` in env ``k`` of the native vector env, all stepped together.

    Env ``k`` is seeded ``seed + k``, so episode ``k`` is the one :func:`run_episode`
    plays with that seed and options. A trained policy acts on the whole batch in one
    call; a classical ``controller`` gets one instance per env (they keep state).
    ``residual`` (controller name, scale): the policy's output is a residual on that
    controller's action (agents.residual), as the run was trained.
    """
    n = venv.num_envs
    if len(options) != n:
        raise ValueError(f"{len(options)} episode options for {n} envs")
    keys = sorted({k for o in options for k in o})
    batched = {k: [o.get(k) for o in options] for k in keys}
    for k in ("level", "params", "region"):
        if k in batched and any(v != batched[k][0] for v in batched[k]):
            raise ValueError(f"reset option {k!r} must be the same in every episode of a batch")
        if k in batched:
            batched[k] = batched[k][0]
    obs, _ = venv.reset(seed=seed, options=batched)
    controllers = [make_controller(controller, venv, k) for k in range(n)] if controller else None
    base = None
    if residual is not None:
        from agents.residual import Residual

        base = Residual(residual[0], venv, residual[1])
        base.observe(obs)
    stack = FrameStack(n, frame_stack, obs.shape[1]) if frame_stack > 1 else None
    b = venv.batch
    rec = {k: np.zeros((venv.max_episode_steps, n)) for k in TRACE_KEYS}
    state, start = None, np.ones(n, dtype=bool)
    for t in range(venv.max_episode_steps):
        if controllers is not None:
            action = np.stack([c.act(o) for c, o in zip(controllers, obs)]).astype(np.float32)  # as predict gives
        else:
            o = obs if norm is None else norm.normalize_obs(obs)
            if stack is not None:
                o = stack.push(o)
            action, state = policy.predict(o, state=state, episode_start=start, deterministic=True)
            if base is not None:
                action = base.combine(action)
        start[:] = False
        obs, reward, _, _, info = venv.step(action)
        if base is not None:
            base.observe(obs)
        _record_step(rec, t, b, info, action, reward)
    results = []
    for k, o in enumerate(options):
        arrays = {name: v[:, k].copy() for name, v in rec.items()}
        cfg = b.cfg
        targets = (b.target_wob[k], b.target_speed[k])
        results.append(_episode_result(arrays, cfg.control_period, *targets, o, seed + k, cfg.success_tail_seconds))
    return results
