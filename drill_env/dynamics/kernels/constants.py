"""Packed-parameter offsets, law and drive codes, modes, and the fast-math flags every kernel compiles with."""

from __future__ import annotations

from drill_env.bit_laws import FAST_MATH

# packed-parameter offsets (numba freezes globals at compile time: a change here recompiles only
# after the package-wide staleness check, drill_env.warmup.clear_stale_cache)
P_N = 0
P_CRT = 1
P_CRB = 2
P_RB = 3
P_LAMBDA = 4
P_MUC = 5
P_MUS = 6
P_LAW = 7
P_DV = 8
P_DRIVE = 9
P_VMAX = 10
P_RA = 11
P_LA = 12  # stored as 1/L
P_KT = 13
P_KE = 14
P_GEAR = 15
P_DELTA = 16  # Stribeck exponent delta of the bit law (1: the paper's exponential)
P_WEXP = 17  # exponent alpha of the WOB in the bit torque (1: proportional, the paper)
P_WREF = 18  # reference WOB of that law (N)
P_AGEING = 19  # contact ageing b: friction coefficient gained per e-fold of contact age (0: no memory)
P_AGE_RATE = 20  # 1 / theta_c (1/s)
P_SLIP_RATE = 21  # 1 / D_c (1/rad)
P_WGAIN = 22  # WOB's response to the torque on bit beta (N per N m; 0: the WOB is the command's)
P_AGE_FORM = 23  # the memory's growth with the contact's age: an AGEING_* code of drill_env.bit_laws
P_ILIM = 24  # R i_max: the armature voltage drop at the drive's current limit (V; 0: no limit)
P_AGE_EXP = 25  # exponent p of the power-law memory (AGEING_POWER; unused by the other forms)
P_CHAIN = 26  # 1/J of each disk, then stiffnesses, then dampings

LAW_PAPER = 0
LAW_KARNOPP = 1
DRIVE_TORQUE = 0
DRIVE_DC_MOTOR = 1

STICK = 0
SLIP = 1
SLIP_POS = 1
SLIP_NEG = 2
BAND_FWD = 3
BAND_BWD = 4

MAX_EVENTS_PER_STEP = 16

# the bit's laws' constants and the fast-math subset live with the laws (drill_env.bit_laws)
_FAST = FAST_MATH
