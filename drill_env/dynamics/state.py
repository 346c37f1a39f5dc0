"""Where each physical quantity sits in the kernels' state vector.

The ground of the dynamics layer: :mod:`drill_env.dynamics.bit` (the bit's laws on a
state), the simulator's face :mod:`drill_env.dynamics.model` and every layer above read the
state through :class:`StateIndex`, never by hand-written offsets.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["StateIndex"]


@dataclass(frozen=True)
class StateIndex:
    """Where each physical quantity sits in the state vector of an ``n_disks`` chain."""

    n_disks: int

    @property
    def dim(self) -> int:
        """State dimension ``2 N + 2``."""
        return 2 * self.n_disks + 2

    def speed(self, disk: int) -> int:
        """Index of the angular speed of ``disk`` (0 = table, -1 = bit)."""
        return 2 * (disk % self.n_disks)

    def twist(self, connection: int) -> int:
        """Index of the twist of ``connection`` (1 = table to first pipe disk, -1 = collar to bit)."""
        c = connection % self.n_disks if connection < 0 else connection
        if c < 0 or not 1 <= c <= self.n_disks - 1:
            raise ValueError(f"connection must be in 1..{self.n_disks - 1} or negative, got {connection}")
        return 2 * c - 1

    @property
    def table_speed(self) -> int:
        """Index of the table speed."""
        return 0

    @property
    def bit_speed(self) -> int:
        """Index of the bit speed."""
        return 2 * self.n_disks - 2

    @property
    def collar_speed(self) -> int:
        """Index of the collar speed."""
        return 2 * self.n_disks - 4

    @property
    def bit_twist(self) -> int:
        """Index of the collar-to-bit twist x_b."""
        return 2 * self.n_disks - 3

    @property
    def current(self) -> int:
        """Index of the armature current."""
        return 2 * self.n_disks - 1

    @property
    def table_angle(self) -> int:
        """Index of the table angle."""
        return 2 * self.n_disks

    @property
    def contact_age(self) -> int:
        """Index of the bit-rock contact's age (s), the friction's memory."""
        return 2 * self.n_disks + 1

    def complete(self, z: np.ndarray) -> np.ndarray:
        """A state of this layout from ``z``; a state saved before the contact age (``2 N + 1`` long) gets age 0."""
        z = np.asarray(z, dtype=np.float64)
        if z.shape[-1] == self.dim - 1:
            pad = np.zeros((*z.shape[:-1], 1))
            return np.concatenate([z, pad], axis=-1)
        return z

    def twists(self) -> slice:
        """Slice of all twists (use with step 2)."""
        return slice(1, 2 * self.n_disks - 2, 2)

    def speeds(self) -> slice:
        """Slice of all disk speeds (use with step 2)."""
        return slice(0, 2 * self.n_disks - 1, 2)
