"""
The twin's real-time factor on one core: sensors off, and with the stereo camera on.

Run: ``python benchmarks/bench_twin.py [--seconds S]``. Drives the forward gait
(rho 0.08 m) through the pressure path into the twin; with the camera, renders a
640x240 side-by-side pair (two 320x240 eyes, 60 mm apart) at 30 fps of sim time,
headless (``MUJOCO_GL=egl``). Goals from issue 11: >= 10x without the camera,
>= 1x with it.
"""

import argparse
import os

os.environ.setdefault('OMP_NUM_THREADS', '1')
os.environ.setdefault('MUJOCO_GL', 'egl')

from tetrabot_ros.model.gait import GaitCommand, Mode  # noqa: E402
from tetrabot_ros.model.params import load_params  # noqa: E402
from tetrabot_ros.sim.drive import run_gait, summary  # noqa: E402
from tetrabot_ros.sim.twin import Twin  # noqa: E402


def measure(seconds, camera):
    """Return the summary of one run, rendering stereo at 30 fps if ``camera``."""
    params = load_params()
    twin = Twin(params)
    every = max(1, round(1.0 / (30.0 * params.tick)))
    frames = []

    def render(tw, k):
        if k % every == 0:
            frames.append(tw.stereo_frame().shape)

    result = run_gait(twin, GaitCommand(Mode.FORWARD, 0.08, 0.08), seconds,
                      on_tick=render if camera else None)
    twin.close()
    out = summary(result)
    out['frames'] = len(frames)
    return out


def main():
    """Print the real-time factors and whether the goals are met."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--seconds', type=float, default=10.0, help='simulated seconds')
    args = parser.parse_args()
    off = measure(args.seconds, False)
    print(f'sensors off: rtf {off["rtf"]:.1f}x (goal >= 10x: '
          f'{"met" if off["rtf"] >= 10 else "NOT met"})')
    on = measure(args.seconds, True)
    print(f'stereo 640x240 at 30 fps: rtf {on["rtf"]:.2f}x, {on["frames"]} pairs '
          f'(goal >= 1x: {"met" if on["rtf"] >= 1 else "NOT met"})')


if __name__ == '__main__':
    main()
