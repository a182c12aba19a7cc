"""
The two pressure maps in the twin: tip-path error against the commanded circle, and speed.

Run: ``python benchmarks/bench_pressure_map.py [--taus 100 400]``. For each gait the
twin tests use (test/sim/test_twin_gaits.py: rho 0.08 m, forward with rho3 0.04 and
rho4 0.10, and forward at rho_max) and each map (``common_mode``, the default, and the
paper's ``linear``), drives the canonical gait through the pressure path into the twin
(one settle second, then 5 s at tau 100 or 12 s at tau 400) and prints:

* ``map mm``: the shape the 12 commanded pressures encode against the commanded one:
  each limb's tip from eq (2) of its differential lengths (P_i - mean P) / gain and
  eqs (4)-(6), against the tip of the gait's (theta, phi) (eq 12 through eq 8), RMS
  and max over every limb and tick after the first period: what the map alone distorts;
* ``tip mm``: the twin's actual tips (``Twin.tip_positions()`` taken into the hub
  frame) against the commanded tips (``kinematics.robot_centrelines`` of the gait's
  (theta, phi) at the same tick), RMS and max over the same ticks: the map plus the
  regulator lag, the servos and the ground contact (the standing limbs sag some 50 mm
  under the robot's weight at rest);
* ``path mm``: the same with each limb's sag at rest (the first tick) taken off: the
  error of the tip's path about its rest position;
* net dx, dy [mm], yaw [rad], speed [mm/s] in the start frame, and the saturated and
  limited (held back by max_step_bar) muscle-ticks.
"""

import argparse
import os

os.environ.setdefault('OMP_NUM_THREADS', '1')
os.environ.setdefault('MUJOCO_GL', 'egl')

import numpy as np  # noqa: E402

from tetrabot_ros.model import kinematics as k  # noqa: E402
from tetrabot_ros.model.gait import Gait, GaitCommand, Mode  # noqa: E402
from tetrabot_ros.model.params import load_params, PRESSURE_MAPS  # noqa: E402
from tetrabot_ros.sim.drive import run_gait, summary  # noqa: E402
from tetrabot_ros.sim.twin import Twin  # noqa: E402

#: The gaits of test/sim/test_twin_gaits.py: (label, mode, rho3, rho4).
GAITS = (('forward', 'forward', 0.08, 0.08), ('backward', 'backward', 0.08, 0.08),
         ('turn_left', 'turn_left', 0.08, 0.08), ('turn_right', 'turn_right', 0.08, 0.08),
         ('curve left 0.04/0.10', 'forward', 0.04, 0.10),
         ('forward 0.12', 'forward', 0.12, 0.12))
SECONDS = {100: 5.0, 400: 12.0}


def tips(theta, phi, L):
    """Return the four limb tips in the robot (hub) frame, (4, 3), eqs (4)-(6), (9)."""
    return k.robot_centrelines(theta, phi, L, n=2)[:, -1]


def measure(pressure_map, mode, rho_left, rho_right, tau):
    """Return the summary of one run with the tip errors (RMS, max) in metres."""
    params = load_params(pressure_map=pressure_map, gait_period_ticks=float(tau))
    twin = Twin(params)
    gait = Gait(params)
    outs = []
    step = gait.step

    def recording_step(t, command=None):
        out = step(t, command)
        outs.append(out)
        return out

    gait.step = recording_step
    skip = int(round(params.period / params.tick))     # the first period: rho ramps up
    map_err, tip_err, path_err, rest = [], [], [], []

    def on_tick(tw, i):
        out = outs[-1]
        want = tips(out.theta, out.phi, params.limb_length)
        pos, rot = tw.pose()
        actual = (tw.tip_positions() - pos) @ rot          # world to hub frame
        if i == 1:                                         # at rest: the sag under load
            rest.append(actual - want)
        if i <= skip:
            return
        p = out.pressures.reshape(4, 3)
        theta, phi = k.config_from_lengths((p - p.mean(1, keepdims=True)) /
                                           params.pressure_gain_bar_per_m, params.muscle_radius)
        map_err.append(np.linalg.norm(tips(theta, phi, params.limb_length) - want, axis=1))
        tip_err.append(np.linalg.norm(actual - want, axis=1))
        path_err.append(np.linalg.norm(actual - want - rest[0], axis=1))

    result = run_gait(twin, GaitCommand(Mode(mode), rho_left, rho_right), SECONDS[tau],
                      gait=gait, on_tick=on_tick)
    twin.close()
    out = summary(result)
    for name, err in (('map', map_err), ('tip', tip_err), ('path', path_err)):
        err = np.array(err)
        out[f'{name}_rms_m'] = float(np.sqrt(np.mean(err ** 2)))
        out[f'{name}_max_m'] = float(err.max())
    return out


def main():
    """Print the table: every gait, tau and map."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--taus', type=int, nargs='+', default=[100, 400], choices=SECONDS,
                        help='gait periods [ticks] (default 100 400)')
    args = parser.parse_args()
    print('| gait | tau | map | map mm RMS/max | tip mm RMS/max | path mm RMS/max | dx mm | '
          'dy mm | yaw rad | speed mm/s | saturated | limited |')
    print('|---|---|---|---|---|---|---|---|---|---|---|---|')
    for tau in args.taus:
        for label, mode, rho_left, rho_right in GAITS:
            for pmap in PRESSURE_MAPS:
                s = measure(pmap, mode, rho_left, rho_right, tau)
                print(f'| {label} | {tau} | {pmap} | {1e3 * s["map_rms_m"]:.1f} / '
                      f'{1e3 * s["map_max_m"]:.1f} | {1e3 * s["tip_rms_m"]:.1f} / '
                      f'{1e3 * s["tip_max_m"]:.1f} | {1e3 * s["path_rms_m"]:.1f} / '
                      f'{1e3 * s["path_max_m"]:.1f} | {1e3 * s["dx_m"]:+.1f} | '
                      f'{1e3 * s["dy_m"]:+.1f} | {s["yaw_rad"]:+.3f} | '
                      f'{1e3 * s["speed_m_s"]:.1f} | {s["saturated_ticks"]} | '
                      f'{s["limited_ticks"]} |', flush=True)


if __name__ == '__main__':
    main()
