"""
Tumble: tip the robot over one edge of its support triangle, closed on the IMU.

A tetrahedron's faces each share an edge with every other face, so one tumble takes the
robot from any top limb to any other: the chosen stance limb (the target) comes up and
the top limb lands behind the edge of the other two. :class:`Tumble` runs it through the
gait (``Mode.TUMBLE``, :func:`~tetrabot_ros.model.gait.tumble_targets`):

1. *remap*: the gait's orientation becomes (top: the limb up now, front: the target), so
   the tumble's pose, defined on the roles, pushes with the target; the gait ramps to
   neutral first, as every remap does;
2. *push*: the target bends into the floor and the two edge limbs toward it, until the
   old top limb's axis has been ``RELEASE_DEG`` or more from up for ``RELEASE_HOLD_S``
   (past that the robot falls onto the new face by itself), or ``timeout`` s;
3. *settle*: stop (every limb straight) for ``SETTLE_S``; the attempt succeeded when the
   target is the limb nearest up and within ``tolerance`` of it.

An attempt that fails starts another from whatever limb is up then, ``attempts`` in all
(:func:`_next_goal`): where the direct tumble did not go (an obstacle in its way, as the
wall beside a ledge), the robot goes round, by another limb first.
The generator hands the result on (:mod:`~tetrabot_ros.core.generator`). Times ``t`` are
seconds on one clock; ``up`` is the IMU's up in the gait frame of the gait's orientation.
"""

from __future__ import annotations

import enum
import math
from typing import Callable, Optional

import numpy as np
import numpy.typing as npt

from ..model.gait import Gait, GaitCommand, Mode
from ..model.kinematics import limb_axes, Orientation, orientation_for, top_limb_from_up

#: The push ends when the old top limb's axis has stayed at least RELEASE_DEG from up ...
RELEASE_DEG = 70.0
#: ... this long [s].
RELEASE_HOLD_S = 0.3
#: Straight limbs this long [s] after the release before the result is read.
SETTLE_S = 1.5


class Phase(enum.Enum):
    """Where a tumble is."""

    IDLE = 'idle'
    REMAP = 'remap'
    PUSH = 'push'
    SETTLE = 'settle'


def tumble_orientation(top_limb: int, target: int) -> Orientation:
    """Return the gait orientation a tumble from ``top_limb`` to ``target`` pushes in."""
    found: Orientation = orientation_for(top_limb, target)
    return found


def landed_orientation(old_top: int, target: int) -> Orientation:
    """
    Return the orientation after a tumble: the target on top, the old top limb in front.

    The old top limb lands beyond the edge the robot rolled over, so forward goes on
    the way it tumbled.
    """
    found: Orientation = orientation_for(target, old_top)
    return found


class Tumble:
    """One tumble (with retries) of ``gait``: :meth:`start`, then :meth:`update` each tick."""

    def __init__(self, gait: Gait, timeout: float = 10.0, tolerance: float = 0.35,
                 attempts: int = 1,
                 remap: Optional[Callable[[Orientation], object]] = None) -> None:
        """
        Set the push's time limit [s], the final tolerance [rad] and the attempts.

        ``remap(orientation)`` asks for a remap (default: ``gait.set_orientation``; the
        generator passes its own request, which also keeps its requested orientation).
        """
        self.gait = gait
        self.remap = remap or gait.set_orientation
        self.timeout = timeout
        self.tolerance = tolerance
        self.attempts = attempts
        self.active = False
        self.phase = Phase.IDLE
        self.target: Optional[int] = None
        self.goal: Optional[int] = None        # this attempt's (the target, or a limb on the way)
        self.from_limb: Optional[int] = None
        self.result = ''
        self.tried = 0
        self.landed: Optional[Orientation] = None   # to remap to once done (the generator)
        self._t_phase = 0.0
        self._t_below: Optional[float] = None
        self._plan: Optional[Orientation] = None
        self._why = ''

    def start(self, t: float, up_robot: Optional[npt.ArrayLike],
              target: int) -> tuple[bool, str]:
        """Start a tumble that brings physical limb ``target`` up; return (started, message)."""
        if target not in (1, 2, 3, 4):
            raise ValueError(f'target limb must be 1..4, got {target!r}')
        self.active, self.result, self.tried, self.landed = False, '', 0, None
        if up_robot is None:
            self.result = 'no fresh IMU: the tumble needs to know which limb is up'
            return False, self.result
        top, cos = top_limb_from_up(up_robot)
        if top == target:
            tilt = _degrees(cos[top - 1])
            self.result = f'limb {target} is already on top (tilt {tilt:.0f} deg)'
            return False, self.result
        self.target = target
        self._begin(t, top)
        return True, f'tumble: limb {target} up (limb {top} is up now)'

    def _begin(self, t: float, top: int, goal: Optional[int] = None) -> None:
        """Start an attempt from ``top``: remap to push with ``goal`` (default: the target)."""
        assert self.target is not None
        self.tried += 1
        self.active = True
        self.from_limb, self.goal = top, goal or self.target
        self._plan = tumble_orientation(top, self.goal)
        self.remap(self._plan)
        self.phase, self._t_phase, self._t_below = Phase.REMAP, t, None

    def cancel(self, why: str = 'cancelled') -> None:
        """Stop the tumble (the gait then follows the operator again)."""
        if self.active:
            self.active, self.phase = False, Phase.IDLE
            self.result = why

    def _up_robot(self, up: Optional[npt.ArrayLike]) -> Optional[npt.NDArray[np.float64]]:
        """Return ``up`` (gait frame) in the robot's physical frame."""
        if up is None:
            return None
        rotation = np.asarray(self.gait.orientation.rotation)
        back: npt.NDArray[np.float64] = rotation.T @ np.asarray(up, dtype=float)
        return back

    def update(self, t: float, up: Optional[npt.ArrayLike] = None) -> Optional[GaitCommand]:
        """Return the gait's command at ``t`` (``up``: gait frame), or None once ended."""
        if not self.active:
            return None
        up_robot = self._up_robot(up)
        if self.phase is Phase.REMAP:
            if self.gait.orientation != self._plan or self.gait.remapping:
                return GaitCommand(Mode.STOP)
            self.phase, self._t_phase = Phase.PUSH, t
        if self.phase is Phase.PUSH:
            return self._push(t, up_robot)
        return self._settle(t, up_robot)

    def _push(self, t: float, up_robot: Optional[npt.NDArray[np.float64]]) -> GaitCommand:
        """Push until the old top limb has come down, or time out."""
        assert self.from_limb is not None
        if up_robot is not None and float(limb_axes()[self.from_limb - 1] @ up_robot) <= \
                math.cos(math.radians(RELEASE_DEG)):
            self._t_below = t if self._t_below is None else self._t_below
        else:
            self._t_below = None
        if self._t_below is not None and t - self._t_below >= RELEASE_HOLD_S:
            self.phase, self._t_phase = Phase.SETTLE, t
            return GaitCommand(Mode.STOP)
        if t - self._t_phase >= self.timeout:
            why = 'no fresh IMU' if up_robot is None else \
                f'limb {self.from_limb} did not come down in {self.timeout:g} s'
            self.phase, self._t_phase = Phase.SETTLE, t
            self._why = why
            return GaitCommand(Mode.STOP)
        self._why = ''
        return GaitCommand(Mode.TUMBLE)

    def _settle(self, t: float,
                up_robot: Optional[npt.NDArray[np.float64]]) -> Optional[GaitCommand]:
        """Rest, then read the result: done, another attempt, or failed."""
        if t - self._t_phase < SETTLE_S:
            return GaitCommand(Mode.STOP)
        assert self.target is not None and self.from_limb is not None
        if up_robot is None:
            self._fail('no fresh IMU after the tumble')
            return None
        top, cos = top_limb_from_up(up_robot)
        tilt = _degrees(cos[self.target - 1])
        if top == self.target and cos[self.target - 1] >= math.cos(self.tolerance):
            self.active, self.phase = False, Phase.IDLE
            self.landed = landed_orientation(self.from_limb, self.target)
            self.result = (f'done: limb {self.target} up (tilt {tilt:.0f} deg) after '
                           f'{self.tried} attempt(s)')
            return None
        why = self._why or f'limb {top} is up, limb {self.target} at {tilt:.0f} deg'
        if self.tried >= self.attempts:
            self._fail(why)
            return None
        self._begin(t, top, _next_goal(top, self.from_limb, self.goal, self.target, cos))
        return GaitCommand(Mode.STOP)

    def _fail(self, why: str) -> None:
        """End the tumble as failed, saying why."""
        self.active, self.phase = False, Phase.IDLE
        self.result = f'failed after {self.tried} attempt(s): {why}'


def _degrees(cos: float) -> float:
    """Return the angle [deg] of a cosine."""
    return math.degrees(math.acos(max(-1.0, min(1.0, float(cos)))))


def _next_goal(top: int, came_from: int, goal: Optional[int], target: int,
               cos: npt.ArrayLike) -> int:
    """
    Return the limb the next attempt brings up, after one that did not end on ``target``.

    ``top`` is up now (``cos``: each limb axis's cosine with up), the last attempt went
    from ``came_from`` toward ``goal``. Reached a limb on the way: now the target. The
    target nearest up but leaning (no edge to tip over toward it), or the direct tumble
    failed: by another limb, the one nearest up of those neither up now nor the target
    (nor, leaning, the limb just left, where the obstacle is). A tumble on the way
    failed: the direct one again.
    """
    c = np.asarray(cos, dtype=float)
    if top == goal and goal != target:
        return target
    if top == target or goal == target:
        others = [k for k in (1, 2, 3, 4) if k not in (top, target, came_from)] or \
            [k for k in (1, 2, 3, 4) if k not in (top, target)]
        return max(others, key=lambda k: float(c[k - 1]))
    return target
