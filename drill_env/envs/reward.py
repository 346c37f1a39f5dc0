"""The reward and its terms, written once for every tier (the lumped string, the rig, the wave string).

Per control period, with ``f`` the share of it the bit was stuck, ``W`` the WOB and ``W*``
its target, ``w`` the mean bit speed and ``w*`` its target, and ``e = |a - a_prev|^2`` the
change of the action:

    r = - k_stick f - k_wob |W - W*| / W* - k_speed |w - w*| / w* + k_rop min(W w / (W* w*), 1)
        - k_effort e + k_on (1 - f) exp(-(|W - W*| / (tol_W W*))^2 - (|w - w*| / (tol_w w*))^2)

Off bottom (``W* = 0``) the WOB and ROP terms drop out and the on-target bump judges the
speed alone. No fast-math: the arithmetic is the lumped env's step, operation by operation.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["reward_terms", "reward_batch", "REWARD_KEYS", "TERM_KEYS"]

REWARD_KEYS = (
    "reward_stick",
    "reward_wob_tracking",
    "reward_bit_speed_tracking",
    "reward_rop",
    "reward_effort",
    "reward_on_target",
)
"""The info entries of the reward's six terms, in order."""
TERM_KEYS = (*REWARD_KEYS, "rop_proxy")
"""The info entries of :func:`reward_batch`'s terms, in order."""


@njit(cache=True, error_model="numpy", inline="always")
def reward_terms(
    k_stick: float,
    k_wob: float,
    k_speed: float,
    k_rop: float,
    k_effort: float,
    k_on: float,
    tol_wob: float,
    tol_speed: float,
    stick_fraction: float,
    wob: float,
    wob_target: float,
    bit_speed: float,
    speed_target: float,
    effort: float,
) -> tuple[float, float, float, float, float, float, float]:
    """``(stick, wob, speed, rop, effort, on_target, rop_proxy)``: the signed terms, then ``W w / (W* w*)``."""
    rel_speed = abs(bit_speed - speed_target) / speed_target
    if wob_target > 0.0:
        rel_wob = abs(wob - wob_target) / wob_target
        rop = max(wob * bit_speed, 0.0) / (wob_target * speed_target)
    else:
        rel_wob = 0.0
        rop = 0.0
    r_stick = k_stick * stick_fraction
    r_wob = k_wob * rel_wob
    r_speed = k_speed * rel_speed
    r_rop = k_rop * min(rop, 1.0)
    r_effort = k_effort * effort
    x_w = rel_wob / tol_wob
    x_s = rel_speed / tol_speed
    r_on = k_on * (1.0 - stick_fraction) * math.exp(-(x_w * x_w) - x_s * x_s)
    return r_stick, r_wob, r_speed, r_rop, r_effort, r_on, rop


@njit(cache=True, error_model="numpy")
def reward_batch(
    weights: np.ndarray,
    stick_fraction: np.ndarray,
    wob: np.ndarray,
    wob_target: np.ndarray,
    bit_speed: np.ndarray,
    speed_target: np.ndarray,
    effort: np.ndarray,
    active: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`reward_terms` for a batch: the rewards, and the seven terms of each row (0 where not ``active``).

    ``weights`` holds the eight leading arguments of :func:`reward_terms` (signed weights, then the tolerances).
    """
    n = stick_fraction.shape[0]
    rewards = np.zeros(n)
    terms = np.zeros((n, 7))
    for i in range(n):
        if not active[i]:
            continue
        t = reward_terms(
            weights[0],
            weights[1],
            weights[2],
            weights[3],
            weights[4],
            weights[5],
            weights[6],
            weights[7],
            stick_fraction[i],
            wob[i],
            wob_target[i],
            bit_speed[i],
            speed_target[i],
            effort[i],
        )
        for k in range(7):
            terms[i, k] = t[k]
        rewards[i] = t[0] + t[1] + t[2] + t[3] + t[4] + t[5]
    return rewards, terms
