"""
The twin's real-time factor on one core: camera off, and with the stereo camera on.

Run: ``python benchmarks/bench_twin.py [--seconds S] [--repeat N] [--cpu C] [--check]``
(``--check``: 3 simulated seconds a run; exit 1 when a goal is missed, as
``./run bench --check`` runs it).

The process pins itself to one core (``--cpu``, default the last it may use) before
MuJoCo or the renderer start, so every thread of theirs shares it, and renders with
``LP_NUM_THREADS=0`` (llvmpipe draws in the calling thread: on one core its worker
threads only add switches) unless the environment sets it.

1. Camera off: the forward gait (rho 0.08 m) through the pressure path into the twin
   (``sim.drive.run_gait``: Gait, pressure map, ITV3050 lag, hinge targets, then
   ``mj_step``; the hub IMU is computed inside ``mj_step``). The baseline, in the same
   run: bare ``mj_step`` of the same model replaying the servo targets and stiffnesses
   the twin set, with no Python between the chunks; it must end in the same state, so
   both did the same physics and their ratio is the share of time MuJoCo takes.
2. Camera on: the same run, rendering a 640x240 side-by-side pair (two 320x240 eyes,
   60 mm apart) every 1/30 s of simulated time (``MUJOCO_GL=egl``); the time per pair
   is measured too.

Real-time factors are simulated seconds per CPU second of this process (the work of the
one core, which other jobs on a shared machine do not inflate) and per wall second (what
one sees, lowered by their share of the core); each is the best of ``--repeat`` runs,
the median beside it, with the load average. Goals from issue 11, per CPU second:
>= 10x with the camera off, >= 1x with it on.
"""

import argparse
import os
import statistics
import sys
import time

os.environ.setdefault('OMP_NUM_THREADS', '1')
os.environ.setdefault('MUJOCO_GL', 'egl')
os.environ.setdefault('LP_NUM_THREADS', '0')

GOALS = {'camera_off': 10.0, 'camera_on': 1.0}      # real-time factors
FPS = 30.0


def pin(cpu):
    """Pin this process to core ``cpu`` (default: the last allowed); return the core."""
    allowed = sorted(os.sched_getaffinity(0))
    cpu = allowed[-1] if cpu is None else cpu
    if cpu not in allowed:
        sys.exit(f'--cpu {cpu}: this process may only use cores {allowed}')
    os.sched_setaffinity(0, {cpu})
    return cpu


class Clock:
    """CPU time of this process (all its threads, on the one core) and wall time."""

    def __init__(self):
        self.cpu, self.wall = time.process_time(), time.perf_counter()

    def rtf(self, sim_s):
        """Return (per CPU second, per wall second) real-time factors of ``sim_s``."""
        return (sim_s / (time.process_time() - self.cpu),
                sim_s / (time.perf_counter() - self.wall))


def nominal_twin():
    """Return the twin of the model file's parameters and the nominal physics."""
    from tetrabot_ros.model.params import load_params
    from tetrabot_ros.sim.twin import Twin

    return Twin(load_params())


def twin_run(seconds, camera, make_twin=nominal_twin, command=None):
    """
    Return (rtf, pair_ms, log, final qpos) of one gait run of ``seconds`` after the settle.

    The twin is ``make_twin()``, the command ``command`` (default forward at rho 0.08 m).
    ``rtf`` is :meth:`Clock.rtf` of the whole run (settle included); ``log`` holds the
    servo targets and stiffnesses of every servo period, for the baseline.
    """
    from tetrabot_ros.model.gait import GaitCommand, Mode
    from tetrabot_ros.sim.drive import run_gait

    twin = make_twin()
    params = twin.params
    log = []
    apply = twin._apply

    def logged(p):                      # a copy of 64 + 64 numbers per servo period
        apply(p)
        log.append((twin.data.ctrl.copy(), twin.model.actuator_gainprm[:, 0].copy()))

    twin._apply = logged
    every = max(1, round(1.0 / (FPS * params.tick)))
    render_s = []

    def render(tw, k):
        if k % every == 0:
            t0 = time.process_time()
            tw.stereo_frame()
            render_s.append(time.process_time() - t0)

    if camera:
        twin.stereo_frame()             # start the renderer outside the timed part
    clock = Clock()
    run_gait(twin, command or GaitCommand(Mode.FORWARD, 0.08, 0.08), seconds,
             on_tick=render if camera else None)
    rtf = clock.rtf(twin.t)
    qpos = twin.data.qpos.copy()
    twin.close()
    pair_ms = 1e3 * statistics.median(render_s) if render_s else None
    return rtf, pair_ms, log, qpos


def bare_run(log, qpos, make_twin=nominal_twin):
    """Return the rtf of bare mj_step replaying ``log``; exit if it ends elsewhere."""
    twin = make_twin()                # the same model and start state as the twin run
    mujoco, model, data = twin._mj, twin.model, twin.data
    n = int(round(twin.twin.servo_period / model.opt.timestep))
    mj_step, ctrl = mujoco.mj_step, data.ctrl
    gain, bias = model.actuator_gainprm[:, 0], model.actuator_biasprm[:, 1]
    steps = [(c, kp, -kp) for c, kp in log]
    clock = Clock()
    for c, kp, minus_kp in steps:
        ctrl[:] = c
        gain[:] = kp
        bias[:] = minus_kp
        mj_step(model, data, nstep=n)
    rtf = clock.rtf(data.time)
    if not (data.qpos == qpos).all():
        sys.exit('baseline: the replay did not end in the state of the twin run; the ratio '
                 'would compare different physics')
    return rtf


def gl_renderer():
    """Return the OpenGL renderer string of MuJoCo's offscreen context (llvmpipe: software)."""
    try:
        from OpenGL import GL
        from tetrabot_ros.model.params import load_params
        from tetrabot_ros.sim.twin import Twin

        twin = Twin(load_params())
        twin.renderer(320, 240)
        name = GL.glGetString(GL.GL_RENDERER).decode()
        twin.close()
        return name
    except Exception as err:        # a report line, not a goal: say why it is unknown
        return f'unknown ({err})'


def figures(runs):
    """Return 'best x (median y)' of the per-CPU-second rtfs and the same per wall second."""
    out = []
    for values in zip(*runs):
        out.append(f'{max(values):.1f}x (median {statistics.median(values):.1f}x)')
    return f'{out[0]} per CPU second, {out[1]} per wall second'


def main():
    """Print the real-time factors, their baselines and whether the goals are met."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument('--seconds', type=float, default=10.0,
                    help='simulated seconds of gait per run, after a 1 s settle')
    ap.add_argument('--repeat', type=int, default=3, help='runs of each case')
    ap.add_argument('--cpu', type=int, help='core to pin to (default: the last allowed)')
    ap.add_argument('--check', action='store_true',
                    help='3 s runs; exit 1 when a goal is missed (./run bench --check)')
    args = ap.parse_args()
    seconds = 3.0 if args.check else args.seconds
    cpu = pin(args.cpu)
    print(f'pinned to core {cpu} of {os.cpu_count()}; load average {os.getloadavg()[0]:.2f}; '
          f'OpenGL: {gl_renderer()}, LP_NUM_THREADS={os.environ["LP_NUM_THREADS"]}')
    off, bare, on, pair_ms = [], [], [], []
    for _ in range(max(1, args.repeat)):
        rtf, _, log, qpos = twin_run(seconds, False)
        off.append(rtf)
        bare.append(bare_run(log, qpos))
        rtf, ms, _, _ = twin_run(seconds, True)
        on.append(rtf)
        pair_ms.append(ms)
    best = {name: max(r[0] for r in runs) for name, runs in
            (('camera_off', off), ('bare', bare), ('camera_on', on))}
    share = best['camera_off'] / best['bare']
    print(f'camera off: twin {figures(off)}')
    print(f'  baseline, bare mj_step replaying the same trajectory: {figures(bare)}; '
          f'twin/bare {share:.2f} (the Python side takes {100 * (1 - share):.0f} %)')
    print(f'camera on, 640x240 at {FPS:g} fps: twin {figures(on)}; a stereo pair '
          f'{min(pair_ms):.1f} ms (median {statistics.median(pair_ms):.1f}); '
          f'{best["camera_on"] / best["camera_off"]:.2f} of the camera-off rtf')
    missed = [name for name in GOALS if best[name] < GOALS[name]]
    for name in GOALS:
        print(f'goal {name} >= {GOALS[name]:g}x per CPU second: '
              f'{"NOT met" if name in missed else "met"} ({best[name]:.1f}x)')
    print(f'load average after: {os.getloadavg()[0]:.2f}')
    return 1 if missed and args.check else 0


if __name__ == '__main__':
    sys.exit(main())
