"""
Tumbles in the twin, no ROS: one tumble, a self-correction, and the randomised study.

Driven through :class:`~tetrabot_ros.core.generator.Generator` as the topple story is
(:mod:`~tetrabot_ros.tools.topple`: the twin's IMU in, the 12 pressures out each tick).
:func:`run_tumble` asks for a tumble (:meth:`Generator.tumble_role`) or a
self-correction (:meth:`Generator.self_correct`) and runs until it has ended;
:func:`run_tumble_study` runs that on samples of the gait study's randomised physics
(:func:`~tetrabot_ros.sim.study.sample_physics`) in parallel processes.

By the tetrahedron's symmetry every (from, to) pair of top limbs is the same motion of
the same body on the roles (:func:`~tetrabot_ros.model.gait.tumble_targets`): the twin's
four limbs are alike and the sampled floor tilt has a uniform direction, so the study of
one pair stands for all twelve (docs/tumble.md).
"""

from dataclasses import asdict, dataclass
import math

import numpy as np

from .topple import _Driver, default_config, true_top_limb
from ..model.gait import GaitCommand, Mode
from ..model.kinematics import limb_axes
from ..model.topology import ROLES

#: What ``run_tumble`` can be asked for: a role's limb up, or the self-correction.
WHAT = ('front', 'left', 'right', 'self-correct')


@dataclass
class Tumbled:
    """What :func:`run_tumble` measured."""

    what: str
    started: bool
    result: str          # the generator's: done ..., failed ..., or why it did not start
    seconds: float       # from the request to the end
    top_before: int      # ground truth: the limb nearest up
    top_after: int
    target: int          # the limb the request brings up
    tilt_deg: float      # the target's axis from up at the end
    orientation: tuple   # the generator's (top limb, front limb) at the end

    @property
    def success(self):
        """Return whether the target ended on top, as the generator says and the twin shows."""
        return self.result.startswith('done') and self.top_after == self.target

    def numbers(self):
        """Return the measured numbers as a JSON-friendly dict."""
        return {'what': self.what, 'started': self.started, 'result': self.result,
                'seconds': self.seconds, 'top_before': self.top_before,
                'top_after': self.top_after, 'target': self.target,
                'tilt_deg': self.tilt_deg, 'top_limb': self.orientation[0],
                'front_limb': self.orientation[1], 'success': self.success}


def run_tumble(twin, what='front', config=None, settle_s=1.0, on_tick=None, start_top=None):
    """
    Return the :class:`Tumbled` of one request (:data:`WHAT`) in ``twin``.

    The robot settles ``settle_s`` at rest (and with ``start_top`` is first put on that
    limb by a tumble), then the generator is asked for the tumble (or the
    self-correction, with ``config``'s method and top limb) and the twin runs until it
    has ended, at most the attempts' time limits.
    """
    if what not in WHAT:
        raise ValueError(f'what must be one of {", ".join(WHAT)}, got {what!r}')
    config = config or default_config()
    driver = _Driver(twin, config, on_tick)
    gen = driver.gen
    rest = GaitCommand(Mode.STOP)
    driver.run('settle', rest, settle_s)
    limit = config.self_correct_attempts * (config.tumble_timeout + 10.0)
    if start_top is not None and start_top != true_top_limb(twin):
        gen.tumble(driver.t, start_top, config.self_correct_attempts)
        driver.run('place', rest, limit, until=lambda _: gen.manoeuvre is None)
    top_before = true_top_limb(twin)
    t0 = driver.t
    if what == 'self-correct':
        target = config.self_correct_top_limb
        _, message = gen.self_correct(t0)
    else:
        target = gen.gait.orientation.limb_of_role[ROLES.index(what)]
        _, message = gen.tumble_role(t0, what)
    manoeuvre = gen.manoeuvre
    driver.run(what, rest, limit, until=lambda _: gen.manoeuvre is None)
    started = manoeuvre is not None
    result = manoeuvre.result if started else message
    up = twin.pose()[1].T @ np.array([0.0, 0.0, 1.0])
    tilt = math.degrees(math.acos(max(-1.0, min(1.0, float(limb_axes()[target - 1] @ up)))))
    o = gen.requested
    return Tumbled(what, started, result, driver.t - t0, top_before, true_top_limb(twin),
                   target, tilt, (o.top_limb, o.front_limb))


def _study_job(job):
    """Run one sample of :func:`run_tumble_study` (a process of the pool)."""
    from ..sim.twin import Twin

    i, physics, params, what = job
    twin = Twin(params, physics.twin_params(), tau_s=physics.regulator_tau_s)
    # the self-correction starts from limb 2, 3 or 4 up (by sample), put there by a tumble
    start = 2 + i % 3 if what == 'self-correct' else None
    try:
        return i, run_tumble(twin, what, start_top=start)
    finally:
        twin.close()


def run_tumble_study(n, seed, params, what='front', jobs=1, on_run=None):
    """
    Return [(Physics, Tumbled)] of ``what`` on ``n`` samples of ``seed``'s physics.

    The samples are the gait study's (:func:`~tetrabot_ros.sim.study.sample_physics`);
    a self-correction starts from limb 2, 3 or 4 up (sample i: 2 + i mod 3).
    ``on_run(done, n, i, tumbled)`` is called as each ends. Runs in ``jobs`` processes.
    """
    from ..sim.executors import open_executor
    from ..sim.study import sample_physics

    physics = sample_physics(n, seed)
    jobs_in = [(i, p, params, what) for i, p in enumerate(physics)]
    out = [None] * n
    with open_executor(jobs) as pool:
        results = map(_study_job, jobs_in) if pool is None else pool.map(_study_job, jobs_in)
        for done, (i, tumbled) in enumerate(results, 1):
            out[i] = (physics[i], tumbled)
            if on_run is not None:
                on_run(done, n, i, tumbled)
    return out


def study_numbers(rows):
    """Return the study's report: success fraction, time percentiles, the failures."""
    ok = [t for _, t in rows if t.success]
    times = np.array([t.seconds for t in ok]) if ok else np.array([math.nan])
    return {
        'n': len(rows), 'successes': len(ok), 'fraction': len(ok) / len(rows),
        'seconds': {p: float(np.percentile(times, q)) for p, q in
                    (('p10', 10), ('p50', 50), ('p90', 90), ('max', 100))},
        'within_10_s': sum(t.seconds <= 10.0 for t in ok),
        'failures': [{'physics': asdict(p), **t.numbers()} for p, t in rows if not t.success],
    }
