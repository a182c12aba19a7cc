"""
Remap helpers of the gait generator: which orientation a request or the IMU asks for.

The 12 orientations are the model's (tetrabot_ros.model.kinematics.orientations).
"""

from __future__ import annotations

from typing import Optional, Sequence

import numpy as np
import numpy.typing as npt

from ..model.kinematics import Orientation, orientation_for, orientations

#: A 3-vector (the up direction).
Vector = npt.NDArray[np.float64]


def orientation_keeping_front(top_limb: int, front_limb: Optional[int] = None) -> Orientation:
    """
    Return the orientation with ``top_limb`` on top, keeping ``front_limb`` in front if it can.

    A front limb that is the new top limb (or None) gives the model's default heading.
    """
    if front_limb is not None and front_limb != top_limb:
        found: Orientation = orientation_for(top_limb, front_limb)
    else:
        found = orientation_for(top_limb)
    return found


def next_orientation(orientation: Orientation) -> Orientation:
    """Return the orientation after ``orientation`` of the 12 (``remap_next``), wrapping."""
    every = orientations()
    found: Orientation = every[(orientation.index + 1) % len(every)]
    return found


def up_in_gait_frame(orientation: Orientation,
                     up: Optional[Sequence[float] | Vector]) -> Optional[Vector]:
    """Return the physical-frame ``up`` in ``orientation``'s gait frame (None stays None)."""
    if up is None:
        return None
    rotated: Vector = np.asarray(orientation.rotation) @ np.asarray(up, dtype=float)
    return rotated
