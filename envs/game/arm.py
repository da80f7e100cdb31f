"""The arm of the guessing game: minimum-jerk servo-target paths between the hover poses, sent tick by tick."""

from __future__ import annotations

import numpy as np

from envs.physics import control_start_times
from perception.thesis import STATE_PERIOD
from seamless_sim import motions
from perception.profiles import MIN_JERK_PEAK_SPEED, min_jerk
from seamless_sim.twin import Twin

__all__ = ["Arm", "Trajectory"]

_MOVE_MIN_DURATION = 0.6  # [s] shortest move between hover poses
_clip = np._core.umath.clip  # the ufunc np.clip calls (its Python wrapper costs more than a small call)


class Trajectory:
    """Minimum-jerk joint-target path from ``start`` to ``goal`` (16 joints), sampled at the control rate.

    Args:
        start: Targets (16,) at ``t0``.
        goal: Targets (16,) at the end.
        t0: Start time [s].
        slew: Each joint's setpoint rate limit (16,) [rad/s]: the move is stretched so that no joint's peak
            speed exceeds it.
        min_duration: Shortest duration [s].
    """

    def __init__(self, start: np.ndarray, goal: np.ndarray, t0: float, slew: np.ndarray, min_duration: float):
        self.start, self.goal, self.t0 = start.copy(), goal.copy(), t0
        peak = MIN_JERK_PEAK_SPEED * np.abs(goal - start) / slew  # no joint's peak speed above its slew limit
        self.duration = max(min_duration, float(peak.max(initial=0.0)))

    @classmethod
    def hold(cls, targets: np.ndarray, t0: float) -> Trajectory:
        """Stay at ``targets`` from ``t0`` on."""
        return cls(targets, targets, t0, np.ones_like(targets), 0.0)

    def __call__(self, t: float) -> np.ndarray:
        """Targets (16,) at time ``t`` [s]."""
        return self.sample([t])[0]

    def sample(self, times: list[float]) -> np.ndarray:
        """Targets (len(times), 16) at the given times [s]."""
        if self.duration <= 0:
            s = np.ones(len(times))
        else:
            s = min_jerk((np.asarray(times, dtype=float) - self.t0) / self.duration)
        return self.start + s[:, None] * (self.goal - self.start)

    def done(self, t: float) -> bool:
        """The path has reached its goal at time ``t`` [s]."""
        return t >= self.t0 + self.duration


class Arm:
    """The robot's servo targets in a game: hold, move over a box, open the hand; one tick's controls at a time.

    Args:
        twin: The game's twin (its servo targets, limits and hall-count resolution).
        hover_clearance: Height of the ball's bottom above the box rims while hovering [m].
    """

    def __init__(self, twin: Twin, hover_clearance: float) -> None:
        self.twin = twin
        self.hover_clearance = hover_clearance
        self.poses = motions.hover_poses(hover_clearance)
        self.controls_per_tick = round(STATE_PERIOD * twin.control_rate)
        self._lo, self._hi = twin.lower.copy(), twin.upper.copy()
        self._res = twin.resolution.copy()
        self._actuators = np.array([twin.model.actuator(n).id for n in twin.joint_names])
        self._grip = twin.joint_names.index("left_grip")
        self.reset()

    def reset(self) -> None:
        """Hold the twin's current targets; no box chosen."""
        self.goal: str | None = None
        self.path = Trajectory.hold(self.twin.targets, self.twin.time)

    def move_to(self, box: str) -> None:
        """Start a move over ``box`` (nothing if it is already the goal)."""
        if self.goal == box:
            return
        self.goal = box
        twin = self.twin
        self.path = Trajectory(twin.targets, self.poses[box], twin.time, twin.slew_limit, _MOVE_MIN_DURATION)

    def open_hand(self) -> None:
        """Stop where the path is now and open the gripper."""
        twin = self.twin
        goal = twin.targets.copy()
        goal[self._grip] = 0.0
        self.path = Trajectory(self.path(twin.time), goal, twin.time, twin.slew_limit, 0.0)

    def hold(self, targets: np.ndarray) -> None:
        """Send ``targets`` (16,) from now on (the joint-target game's actions)."""
        self.path = Trajectory.hold(targets, self.twin.time)

    def tick_controls(self) -> np.ndarray:
        """Actuator controls (n_controls, nu) of the next 100 ms tick: the path at each control period.

        Row k is what ``Twin.set_targets(path(t_k + dt), clip=True)`` writes before control period k (clipped
        into the joint limits, rounded to whole hall counts), computed for the whole tick at once.
        """
        twin = self.twin
        d = twin.data
        times = control_start_times(d.time, twin.model.opt.timestep, twin.n_substeps, self.controls_per_tick)
        dt = twin.dt
        q = self.path.sample([t + dt for t in times])
        if not np.isfinite(q).all():
            raise ValueError("servo targets became non-finite")
        lo, hi = self._lo, self._hi
        q = _clip(q, lo, hi)  # np.clip's ufunc without its Python wrapper: the same values
        if twin.quantize_targets:
            q = _clip(np.round(q / self._res) * self._res, lo, hi)
        ctrl = np.empty((len(times), d.ctrl.shape[0]))
        ctrl[:] = d.ctrl
        ctrl[:, self._actuators] = q
        return ctrl
