"""
Summary and picture of a teleop bag (``tetrabot demo``'s, or any recording of the graph).

No rclpy: the bag is read and decoded by :mod:`tetrabot_ros.bag.decode`.
"""

from collections import Counter, defaultdict
import json

import numpy as np

from ...model.gait import Mode
from ...model.pressure import PA_PER_BAR


def load(bag):
    """Return {topic base name: [(s since the first message, message), ...]} of ``bag``."""
    from ...bag.decode import read_messages

    decoded = read_messages(bag, strict=False)   # a summary of what could be read
    t0 = min((items[0][0] for items in decoded.values()), default=0)
    out = defaultdict(list)
    for topic, items in decoded.items():
        name = topic if topic == '/diagnostics' else topic.split('/', 2)[-1]
        out[name] += [((t - t0) * 1e-9, msg) for t, msg in items]
    return out


def named(msg):
    """Return a JointState's values by name."""
    return dict(zip(msg.name, msg.position))


def hub_path(odometry):
    """
    Return (t, xy (n, 2), yaw (n,)) of ``twin/odom`` items in the start frame.

    The start frame is the first message's pose: origin at the hub, +x its heading on
    the floor (the twin's ``tetrabot twin`` numbers use the same frame); yaw unwrapped.
    """
    from ...sim.twin import quat_to_matrix

    t = np.array([s for s, _ in odometry])
    pos = np.array([(m.pose.pose.position.x, m.pose.pose.position.y) for _, m in odometry])
    rot = [quat_to_matrix((q.w, q.x, q.y, q.z))
           for q in (m.pose.pose.orientation for _, m in odometry)]
    heading = np.unwrap([np.arctan2(r[1, 0], r[0, 0]) for r in rot])
    c, s = np.cos(heading[0]), np.sin(heading[0])
    d = pos - pos[0]
    xy = np.column_stack((c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]))
    return t, xy, heading - heading[0]


def mode_at(states, t):
    """Return the gait mode index in force at each time of ``t`` (stop before the first)."""
    if not states:
        return np.zeros(len(t), dtype=int)
    times = np.array([s for s, _ in states])
    modes = np.array([int(v['mode']) for _, v in states])
    k = np.searchsorted(times, t, side='right') - 1
    return np.where(k >= 0, modes[np.maximum(k, 0)], 0)


def report(bag, record_path=None, picture=None):
    """Return the summary text of ``bag``; draw ``picture`` (PNG) if given."""
    topics = load(bag)
    lines = [f'bag {bag}: ' + ', '.join(f'{t} {len(m)}' for t, m in sorted(topics.items()))]
    states = [(t, named(m)) for t, m in topics.get('gait/state', [])]
    if states:
        dt = np.diff([t for t, _ in states] + [states[-1][0]])
        time_in = Counter()
        for (_, s), d in zip(states, dt):
            time_in[list(Mode)[int(s['mode'])].value] += d
        seen = [mode.value for mode in Mode if time_in[mode.value] > 0]
        lines.append('gait modes: ' + ', '.join(f'{m} {time_in[m]:.1f} s' for m in seen))
        lines.append(f'saturated muscle-ticks {int(sum(s["saturated"] for _, s in states))}, '
                     f'held back by max_step {int(sum(s["limited"] for _, s in states))}')
    orients = [json.loads(m.data) for _, m in topics.get('orientation', [])]
    if orients:
        lines.append('orientations: ' + ' -> '.join(
            f'#{o["index"]} (top {o["top_limb"]}, front {o["front_limb"]})' for o in orients))
    cmd = np.array([m.data for _, m in topics.get('pressure/command', [])]) / PA_PER_BAR
    meas = np.array([m.data for _, m in topics.get('pressure/measured', [])]) / PA_PER_BAR
    if cmd.size:
        steps = np.abs(np.diff(cmd, axis=0)).max() if len(cmd) > 1 else 0.0
        lines.append(f'commanded pressures {cmd.min():.2f}..{cmd.max():.2f} bar, '
                     f'largest step {steps:.3f} bar')
    if meas.size:
        lines.append(f'measured pressures {meas.min():.2f}..{meas.max():.2f} bar')
    diags = [s for _, m in topics.get('/diagnostics', []) for s in m.status
             if s.name.startswith('pressure_driver')]
    if diags:
        levels = Counter(int.from_bytes(s.level, 'little') if isinstance(s.level, bytes)
                         else int(s.level) for s in diags)
        last = {kv.key: kv.value for kv in diags[-1].values}
        lines.append(f'driver: {last.get("commands accepted")} commands accepted, '
                     f'{last.get("commands refused")} refused, {last.get("write errors")} '
                     f'write errors; diagnostics OK {levels[0]}, WARN {levels[1]}, '
                     f'ERROR {levels[2]}, STALE {levels[3]}')
    if record_path is not None and record_path.exists():
        from ...hardware.mock import read_record
        rec = read_record(record_path)
        written = np.asarray(rec.pa) / PA_PER_BAR
        lines.append(f'regulators: {len(written)} writes, {written.min():.2f}..'
                     f'{written.max():.2f} bar, last write {np.round(written[-1], 2).tolist()} '
                     f'bar ({"closed cleanly" if rec.closed else "not closed"})')
    ranges = [m.range for _, m in topics.get('obstacle_range', [])]
    if ranges:
        finite = [r for r in ranges if np.isfinite(r)]
        near = f'median obstacle range {np.median(finite):.3f} m' if finite else 'no obstacle'
        lines.append(f'depth frames {len(ranges)}, {near}')
    odometry = topics.get('twin/odom', [])
    path = hub_path(odometry) if len(odometry) > 1 else None
    if path is not None:
        t, xy, yaw = path
        dx, dy = xy[-1]
        travelled = np.hypot(*np.diff(xy, axis=0).T).sum()
        lines.append(f'twin: net dx {dx * 1e3:+.0f} mm, dy {dy * 1e3:+.0f} mm, yaw '
                     f'{np.degrees(yaw[-1]):+.1f} deg (start frame), {travelled * 1e3:.0f} mm '
                     f'travelled by the hub in {t[-1] - t[0]:.1f} s')
    if picture is not None:
        draw(topics, states, cmd, meas, picture, path)
        lines.append(f'picture {picture}')
    return '\n'.join(lines)


def draw(topics, states, cmd, meas, picture, path=None):
    """
    Draw modes over time, commanded vs measured pressures, tip paths and the shape.

    With ``path`` (:func:`hub_path`, the twin's odometry) a fifth panel: the hub's
    path from above, coloured by gait mode.
    """
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    from ...model.kinematics import orientations, robot_centrelines
    from ...model.topology import ROLES
    from ...model.params import load_params

    L = load_params().limb_length
    cols = 2 if path is None else 3
    fig = plt.figure(figsize=(8 * cols, 9))
    ax = fig.add_subplot(2, cols, 1)
    if states:
        t = [s for s, _ in states]
        ax.step(t, [v['mode'] for _, v in states], where='post', color='C0')
        ax.set_yticks(range(len(Mode)), [m.value for m in Mode])
        twin = ax.twinx()
        twin.step(t, [v['orientation'] for _, v in states], where='post', color='C1')
        twin.set_ylabel('orientation index (of 12)', color='C1')
        twin.set_ylim(-0.5, 11.5)
    ax.set(xlabel='t [s]', title='gait mode (blue) and orientation (orange)')
    ax = fig.add_subplot(2, cols, 2)
    t_cmd = [t for t, _ in topics.get('pressure/command', [])]
    t_meas = [t for t, _ in topics.get('pressure/measured', [])]
    for c in (6, 9):   # muscle 1 of limbs 3 and 4
        if cmd.size:
            ax.plot(t_cmd, cmd[:, c], color=f'C{c // 3}', label=f'L{c // 3 + 1}M1 commanded')
        if meas.size:
            ax.plot(t_meas, meas[:, c], color=f'C{c // 3}', ls=':',
                    label=f'L{c // 3 + 1}M1 measured')
    ax.set(xlabel='t [s]', ylabel='bar', title='commanded vs measured pressure')
    ax.legend(fontsize='small', loc='upper right')
    ax = fig.add_subplot(2, cols, cols + 1)
    limbs = topics.get('limb_states', [])
    orient_at = [(t, int(v['orientation'])) for t, v in states]
    tips, k = [], 0
    for t, msg in limbs:
        while k + 1 < len(orient_at) and orient_at[k + 1][0] <= t:
            k += 1
        values = named(msg)
        theta = [values[f'limb{j}_theta'] for j in (1, 2, 3, 4)]
        phi = [values[f'limb{j}_phi'] for j in (1, 2, 3, 4)]
        o = orientations()[orient_at[k][1] if orient_at else 0]
        world = robot_centrelines(theta, phi, L, n=2)[:, -1] @ o.rotation.T
        tips.append(world[[limb - 1 for limb in o.limb_of_role]])   # by role
    if tips:
        tips = np.array(tips) * 1e3
        for j, role in enumerate(ROLES):
            ax.plot(tips[:, j, 0], tips[:, j, 1], lw=0.6, color=f'C{j}', label=role)
        ax.set_aspect('equal', adjustable='datalim')
        ax.legend(fontsize='small', title='role')
    ax.set(xlabel='x [mm] (forward)', ylabel='y [mm] (left)',
           title='tips seen from above, by role (whichever limb plays it)')
    ax = fig.add_subplot(2, cols, cols + 2, projection='3d')
    if limbs:
        values = named(limbs[len(limbs) // 4][1])
        lines = robot_centrelines([values[f'limb{j}_theta'] for j in (1, 2, 3, 4)],
                                  [values[f'limb{j}_phi'] for j in (1, 2, 3, 4)], L) * 1e3
        for j in range(4):
            ax.plot(*lines[j].T, lw=3, color=f'C{j}')
        ax.set_box_aspect((1, 1, 1))
    ax.set(xlabel='x [mm]', ylabel='y [mm]', zlabel='z [mm]',
           title='shape at a quarter of the run (robot frame)')
    if path is not None:
        draw_path(fig.add_subplot(1, cols, cols), states, *path)
    fig.tight_layout()
    fig.savefig(picture, dpi=90)
    plt.close(fig)


def draw_path(ax, states, t, xy, yaw):
    """Draw the hub's path from above in the start frame, each stretch in its mode's colour."""
    modes = mode_at(states, t)
    mm = xy * 1e3
    cuts = np.flatnonzero(np.diff(modes)) + 1
    for a, b in zip(np.r_[0, cuts], np.r_[cuts, len(t)]):
        mode = list(Mode)[modes[a]]
        ax.plot(mm[a:min(b + 1, len(t)), 0], mm[a:min(b + 1, len(t)), 1],
                color=f'C{list(Mode).index(mode)}', lw=1.5,
                label=mode.value if mode.value not in ax.get_legend_handles_labels()[1]
                else None)
    ax.plot(*mm[0], 'k+', markersize=12, label='start')
    ax.plot(*mm[-1], 'ko', label=f'end (yaw {np.degrees(yaw[-1]):+.0f} deg)')
    ax.set_aspect('equal', adjustable='datalim')
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize='small', title='gait mode')
    ax.set(xlabel='x [mm] (start heading)', ylabel='y [mm] (left)',
           title="twin: the hub's path from above (twin/odom), start frame")
