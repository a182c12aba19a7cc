"""
The robustness study: every gait mode in twins whose physics is sampled over stated ranges.

The twin's physics is our guess (``TwinParams``; docs/twin_study.md says where each value
comes from). The study draws ``n`` samples of it over :data:`RANGES`, runs every mode of
:func:`cases` on each sample through the real pressure path (:func:`~.drive.run_gait`),
measures each run (:class:`Motion`), judges it with one definition of "moves the way it
is named" (:func:`moves_named_way`) and reduces the runs per mode to the fraction that do
and the 10th, 50th and 90th percentiles of speed, yaw rate and drift (:func:`report`).

Sample ``i`` of seed ``s`` is drawn from its own generator (``SeedSequence(s).spawn``), so
it is the same however many samples are drawn and in whichever process it runs:
:func:`run_study` gives the same numbers for every ``jobs``, and on a Dask cluster
(``scheduler``, :mod:`.executors`). No ROS.
"""

from concurrent.futures import as_completed
from dataclasses import asdict, dataclass, replace
import math
import time

import numpy as np

from .drive import run_gait
from .executors import open_executor
from .mjcf import TwinParams
from ..hardware.mock import MockBackend
from ..model.gait import GaitCommand, Mode

#: The sampled physics: name -> (low, high, distribution, unit); docs/twin_study.md says
#: why each range. ``log``: uniform in log (a scale x0.5 as likely as x2); the tilt is
#: uniform over the disc of slopes up to its bound, its direction uniform.
RANGES = {
    'friction': (0.4, 1.2, 'uniform', ''),
    'stiffness_scale': (0.5, 2.0, 'log', 'x nominal'),
    'damping_scale': (0.5, 3.0, 'log', 'x nominal'),
    'regulator_tau_s': (0.05, 0.25, 'uniform', 's'),
    'limb_mass_scale': (0.75, 1.25, 'uniform', 'x nominal'),
    'hub_mass_scale': (0.75, 1.25, 'uniform', 'x nominal'),
    'floor_tilt_deg': (0.0, 3.0, 'disc', 'deg'),
}

#: The modes of the study. ``curve_left`` / ``curve_right`` turn while moving: forward
#: with the named side's limb (rho3 left, rho4 right) at CURVE_RATIO of the other's rho.
MODES = ('forward', 'backward', 'turn_left', 'turn_right', 'curve_left', 'curve_right', 'stop')
CURVE_RATIO = 0.5

# --- "moves the way it is named": the thresholds of moves_named_way -----------------------
#: Forward, backward and the curves must advance at least this fast [mm/s] (10 mm in 5 s,
#: the gait tests' "dx > 0.01 m"): below it a robot is not moving, whatever the ratio.
MIN_ADVANCE_MM_S = 2.0
#: Forward and backward: the advance at least this many times the sideways drift.
STRAIGHT_RATIO = 3.0
#: In-place turns: at least this yaw rate [rad/s] toward the named side ...
TURN_MIN_RATE = 0.05
#: ... with less than this net translation [mm/s].
TURN_MAX_TRANSLATION_MM_S = 10.0
#: Curves: at least this yaw rate [rad/s] toward the slower limb's side (3 degrees in 5 s,
#: the gait tests' bound).
CURVE_MIN_RATE = 0.01
#: Stop: the hub stays within this distance [mm] of its start per STOP_WINDOW_S of run.
STOP_MAX_DRIFT_MM = 2.0
STOP_WINDOW_S = 5.0
#: Every mode: limb 1 stays within 60 degrees of up (cos > 0.5) all the run, i.e. the robot
#: has not toppled onto another face (the twin's ``upright``).
UPRIGHT_MIN = 0.5


@dataclass(frozen=True)
class Physics:
    """
    One sample of the twin's physics, the names of :data:`RANGES`.

    :meth:`twin_params` makes the twin's ``TwinParams`` of it; ``regulator_tau_s`` is the
    regulator model's time constant (the Twin's ``tau_s``).
    """

    friction: float = 1.0
    stiffness_scale: float = 1.0
    damping_scale: float = 1.0
    regulator_tau_s: float = MockBackend.options['tau_s'].default
    limb_mass_scale: float = 1.0
    hub_mass_scale: float = 1.0
    floor_tilt_deg: float = 0.0
    floor_tilt_direction_deg: float = 0.0

    def twin_params(self, nominal=None):
        """Return ``nominal`` (default ``TwinParams()``) with this sample's physics."""
        tp = nominal or TwinParams()
        limb = tp.limb_mass * self.limb_mass_scale
        hub = (tp.total_mass - 4.0 * tp.limb_mass) * self.hub_mass_scale
        return replace(tp, friction=self.friction,
                       stiffness_vented=tp.stiffness_vented * self.stiffness_scale,
                       stiffness_per_bar=tp.stiffness_per_bar * self.stiffness_scale,
                       damping=tp.damping * self.damping_scale,
                       limb_mass=limb, total_mass=hub + 4.0 * limb,
                       floor_tilt=math.radians(self.floor_tilt_deg),
                       floor_tilt_direction=math.radians(self.floor_tilt_direction_deg))


def sample_physics(n, seed):
    """Return ``n`` :class:`Physics` drawn over :data:`RANGES`; sample i depends on seed, i."""
    out = []
    for child in np.random.SeedSequence(seed).spawn(n):
        rng = np.random.default_rng(child)
        values = {}
        for name, (low, high, kind, _) in RANGES.items():
            u = float(rng.random())
            if kind == 'log':
                values[name] = low * (high / low) ** u
            elif kind == 'disc':      # uniform over the disc of slope vectors
                values[name] = low + (high - low) * math.sqrt(u)
            else:
                values[name] = low + (high - low) * u
        values['floor_tilt_direction_deg'] = 360.0 * float(rng.random()) - 180.0
        out.append(Physics(**values))
    return out


@dataclass(frozen=True)
class Case:
    """A mode at a radius: ``rho`` [m] is the moving limbs' (a curve's faster limb's)."""

    mode: str
    rho: float

    @property
    def label(self):
        """Return e.g. ``forward 0.08``, or ``stop``."""
        return self.mode if self.mode == 'stop' else f'{self.mode} {self.rho:g}'

    def command(self):
        """Return the :class:`GaitCommand` of this case."""
        slow = CURVE_RATIO * self.rho
        if self.mode == 'curve_left':
            return GaitCommand(Mode.FORWARD, slow, self.rho)
        if self.mode == 'curve_right':
            return GaitCommand(Mode.FORWARD, self.rho, slow)
        return GaitCommand(Mode(self.mode), self.rho, self.rho)


def cases(rho, rho_max, modes=MODES):
    """Return the moving ``modes`` at ``rho`` and at ``rho_max``, then ``stop`` once if named."""
    unknown = sorted(set(modes) - set(MODES))
    if unknown or not modes:
        raise ValueError(f'study modes {unknown or "(none)"}: choose from {", ".join(MODES)}')
    radii = (rho,) if rho == rho_max else (rho, rho_max)
    return [Case(mode, r) for r in radii for mode in MODES
            if mode != 'stop' and mode in modes] + (
        [Case('stop', 0.0)] if 'stop' in modes else [])


@dataclass(frozen=True)
class Motion:
    """
    What one run did, in its start frame (+X the start heading, +Y left).

    ``dx_mm``, ``dy_mm``, ``yaw_rad``: net over the run of ``seconds``; ``excursion_mm``:
    the farthest the hub got from its start; ``upright_min``: the least ``upright``.
    """

    seconds: float
    dx_mm: float
    dy_mm: float
    yaw_rad: float
    excursion_mm: float
    upright_min: float

    @classmethod
    def of_run(cls, run):
        """Return the Motion of a :class:`~.drive.Run`."""
        xy = 1e3 * np.asarray(run.xy, dtype=float)
        return cls(float(run.t[-1] - run.t[0]), float(xy[-1, 0] - xy[0, 0]),
                   float(xy[-1, 1] - xy[0, 1]), float(run.yaw[-1] - run.yaw[0]),
                   float(np.hypot(*(xy - xy[0]).T).max()), float(np.min(run.upright)))

    @property
    def yaw_rate(self):
        """Return the mean yaw rate [rad/s], + counter-clockwise (left)."""
        return self.yaw_rad / self.seconds

    @property
    def drift_mm_s(self):
        """Return the mean sideways velocity [mm/s], + left."""
        return self.dy_mm / self.seconds

    @property
    def translation_mm_s(self):
        """Return the mean speed of the net displacement [mm/s]."""
        return math.hypot(self.dx_mm, self.dy_mm) / self.seconds

    def speed(self, mode):
        """
        Return the speed [mm/s] along ``mode``'s direction.

        That is +X forward and in the curves, -X backward; in the modes that should not
        translate (the turns, stop), the speed of the net displacement.
        """
        if mode in ('forward', 'curve_left', 'curve_right'):
            return self.dx_mm / self.seconds
        if mode == 'backward':
            return -self.dx_mm / self.seconds
        return self.translation_mm_s


def moves_named_way(mode, m):
    """
    Return whether Motion ``m`` is what ``mode`` is named: the one definition of the study.

    - forward / backward: along +X / -X at >= MIN_ADVANCE_MM_S (2 mm/s) and at least
      STRAIGHT_RATIO (3) times the sideways drift;
    - turn_left / turn_right: yaw rate >= TURN_MIN_RATE (0.05 rad/s) counter-clockwise /
      clockwise, with a net translation under TURN_MAX_TRANSLATION_MM_S (10 mm/s);
    - curve_left / curve_right (turning while moving, the named side's limb slower): +X at
      >= MIN_ADVANCE_MM_S and a yaw rate >= CURVE_MIN_RATE (0.01 rad/s) toward that side;
    - stop: the hub never farther than STOP_MAX_DRIFT_MM (2 mm) from its start per
      STOP_WINDOW_S (5 s) of run (2 mm for a run of 5 s or less);
    - every mode: not toppled, ``upright_min`` > UPRIGHT_MIN (limb 1 within 60 deg of up).
    """
    if not m.upright_min > UPRIGHT_MIN:
        return False
    if mode in ('forward', 'backward'):
        along = m.speed(mode)
        return along >= MIN_ADVANCE_MM_S and along >= STRAIGHT_RATIO * abs(m.drift_mm_s)
    if mode in ('turn_left', 'turn_right'):
        side = 1.0 if mode == 'turn_left' else -1.0
        return (side * m.yaw_rate >= TURN_MIN_RATE and
                m.translation_mm_s < TURN_MAX_TRANSLATION_MM_S)
    if mode in ('curve_left', 'curve_right'):
        side = 1.0 if mode == 'curve_left' else -1.0
        return m.speed(mode) >= MIN_ADVANCE_MM_S and side * m.yaw_rate >= CURVE_MIN_RATE
    if mode == 'stop':
        allowed = STOP_MAX_DRIFT_MM * max(1.0, m.seconds / STOP_WINDOW_S)
        return m.excursion_mm < allowed
    raise ValueError(f'unknown study mode {mode!r}; the modes are {", ".join(MODES)}')


def run_case(physics, case, params, seconds, settle_s=1.0):
    """Return the :class:`Motion` of ``case`` for ``seconds`` in a twin of ``physics``."""
    from .twin import Twin

    twin = Twin(params, physics.twin_params(), tau_s=physics.regulator_tau_s)
    try:
        return Motion.of_run(run_gait(twin, case.command(), seconds, settle_s))
    finally:
        twin.close()


def _timed_case(job):
    """Run one (sample, case) job; return its keys, Motion, CPU and wall seconds."""
    i, j, physics, case, params, seconds, settle_s = job
    cpu, wall = time.process_time(), time.perf_counter()
    motion = run_case(physics, case, params, seconds, settle_s)
    return i, j, motion, time.process_time() - cpu, time.perf_counter() - wall


@dataclass
class Study:
    """The samples of ``seed``, the cases and ``motions[i][j]`` (sample i, case j), timings."""

    seed: int
    rho: float
    physics: list
    cases: list
    motions: list
    seconds: float
    settle_s: float
    cpu_s: list          # [i][j] CPU seconds of each run, in its process
    wall_s: float        # the whole study


def run_study(n, seed, params, rho, seconds, jobs=1, settle_s=1.0, on_run=None,
              scheduler=None, executor=None, modes=MODES):
    """
    Return the :class:`Study` of ``n`` samples (``seed``) of ``modes`` at ``rho``, rho_max.

    ``jobs`` > 1 runs the (sample, case) runs in that many processes (spawned: no
    inherited threads); ``scheduler``, a Dask scheduler's address, on its workers
    instead; ``executor``, an open ``concurrent.futures`` executor (of
    :func:`~.executors.open_executor`, kept open across studies), in it. The results
    depend on none of them. ``on_run(done, total, i, case, motion)`` is called as each
    run ends, in the calling process.
    """
    physics = sample_physics(n, seed)
    todo = cases(rho, params.rho_max, modes)
    jobs_list = [(i, j, p, c, params, seconds, settle_s)
                 for i, p in enumerate(physics) for j, c in enumerate(todo)]
    motions = [[None] * len(todo) for _ in physics]
    cpu = [[0.0] * len(todo) for _ in physics]
    wall = time.perf_counter()

    def keep(done, result):
        i, j, motion, cpu_s, _ = result
        motions[i][j], cpu[i][j] = motion, cpu_s
        if on_run is not None:
            on_run(done, len(jobs_list), i, todo[j], motion)

    def run_in(pool):
        if pool is None:
            for done, job in enumerate(jobs_list, 1):
                keep(done, _timed_case(job))
            return
        futures = [pool.submit(_timed_case, job) for job in jobs_list]
        for done, future in enumerate(as_completed(futures), 1):
            keep(done, future.result())

    if executor is not None:
        run_in(executor)
    else:
        with open_executor(jobs, scheduler) as pool:
            run_in(pool)
    return Study(seed, rho, physics, todo, motions, seconds, settle_s, cpu,
                 time.perf_counter() - wall)


def percentiles(values):
    """Return the 10th, 50th and 90th percentiles of ``values`` as a dict p10, p50, p90."""
    p10, p50, p90 = (float(v) for v in np.percentile(np.asarray(values, dtype=float),
                                                     (10, 50, 90)))
    return {'p10': p10, 'p50': p50, 'p90': p90}


def run_numbers(case, motion):
    """Return one run's numbers as the report lists them."""
    return {'mode': case.mode, 'rho_m': case.rho, 'speed_mm_s': motion.speed(case.mode),
            'yaw_rate_rad_s': motion.yaw_rate, 'drift_mm_s': motion.drift_mm_s,
            'named_way': moves_named_way(case.mode, motion), **asdict(motion)}


def report(study):
    """
    Return the study as a JSON-ready dict.

    Per case: the fraction of samples that move the named way and the percentiles of
    speed, yaw rate and drift. Then every sample's physics and runs, the ranges, the
    definition's thresholds and the timings.
    """
    runs = [[run_numbers(c, m) for c, m in zip(study.cases, row)] for row in study.motions]
    summary = []
    for j, case in enumerate(study.cases):
        column = [row[j] for row in runs]
        summary.append({
            'mode': case.mode, 'rho_m': case.rho, 'label': case.label, 'n': len(column),
            'fraction_named_way': float(np.mean([r['named_way'] for r in column])),
            **{key: percentiles([r[key] for r in column])
               for key in ('speed_mm_s', 'yaw_rate_rad_s', 'drift_mm_s')}})
    cpu = [c for row in study.cpu_s for c in row]
    return {
        'n': len(study.physics), 'seed': study.seed, 'rho_m': study.rho,
        'seconds': study.seconds, 'settle_s': study.settle_s,
        'ranges': {name: {'low': lo, 'high': hi, 'distribution': kind, 'unit': unit}
                   for name, (lo, hi, kind, unit) in RANGES.items()},
        'definition': {name: globals()[name] for name in (
            'MIN_ADVANCE_MM_S', 'STRAIGHT_RATIO', 'TURN_MIN_RATE', 'TURN_MAX_TRANSLATION_MM_S',
            'CURVE_MIN_RATE', 'CURVE_RATIO', 'STOP_MAX_DRIFT_MM', 'STOP_WINDOW_S',
            'UPRIGHT_MIN')},
        'cases': summary,
        'samples': [{'index': i, 'physics': asdict(p), 'runs': row}
                    for i, (p, row) in enumerate(zip(study.physics, runs))],
        'timing': {'wall_s': study.wall_s, 'runs': len(cpu),
                   'cpu_s_per_run': float(np.mean(cpu)) if cpu else 0.0,
                   'wall_s_per_run': study.wall_s / len(cpu) if cpu else 0.0},
    }
