"""
``tetrabot commission``'s set-up from the driver's parameters, the run and its report files.

:func:`driver_setup` reads the pressure driver's parameters as the driver does;
:func:`commission` runs the protocol (:mod:`.commission_run`), identifies and judges it,
and :func:`write_report` writes ``commission.txt``, ``commission.json``,
``commission.png`` (the 12 step responses), ``commission.csv`` (the record) and the
measured values as parameter files (``channels.yaml``, ``regulators.yaml``).
"""

from dataclasses import asdict, dataclass
import json
import math
from pathlib import Path
import time

import numpy as np
import yaml

from .commission_run import run_protocol
from ..core.safety import Limits, Supervisor
from ..hardware import backend_class, BACKENDS, ChannelMap, load_channel_map
from ..hardware.channels import channel_map_dict
from ..hardware.commission import (identify, judge, measured_scaling, regulator_lag,
                                   Thresholds, trusted)
from ..model.params import load_params, names, node_key_matches, params_file_sections
from ..model.pressure import PA_PER_BAR
from ..model.topology import channel_name, CHANNELS
from ..ros.parameters import backend_parameters, PRESSURE_DRIVER

DRIVER = '/pressure_driver'


@dataclass
class Setup:
    """What the run needs of the driver's parameters: backend, its options, limits, map."""

    backend: str
    options: dict
    limits: Limits
    channel_map: ChannelMap


def driver_setup(params_files=(), overrides=None, backend=None):
    """
    Return the :class:`Setup` the pressure driver would have with these parameters.

    ``params_files`` are read as the driver reads them (its ``/**/pressure_driver``
    sections, later files winning), then ``overrides`` ({name: value}); the model
    parameters the files give the gait generator (``/**``, ``/**/gait_generator``) set
    ``pressure_max_bar``, ``max_step_bar`` and ``tick``. The limits are the stricter of
    the driver's and the model's.
    """
    driver = {row.name: row.default for row in PRESSURE_DRIVER}
    model = {}
    for path in params_files:
        for key, values in params_file_sections(path):
            if node_key_matches(key, DRIVER):
                driver.update(values)
            if node_key_matches(key, '/gait_generator'):
                model.update({k: v for k, v in values.items() if k in names()})
    driver.update(overrides or {})
    if backend:
        driver['backend'] = backend
    rows = {row.name for row in PRESSURE_DRIVER} | {
        f'{name}.{key}' for name in BACKENDS for key in backend_class(name).options}
    unknown = sorted(set(overrides or {}) - rows)
    if unknown:
        raise ValueError(f'no pressure_driver parameter {", ".join(unknown)}')
    options = {row.name.split('.', 1)[1]: driver.get(row.name, row.default)
               for row in backend_parameters(driver['backend'])}
    params = load_params(None, **model)
    bar = PA_PER_BAR
    limits = Limits(
        min_pa=max(driver['min_pressure_bar'], params.pressure_min_bar) * bar,
        max_pa=min(driver['max_pressure_bar'], params.pressure_max_bar) * bar,
        slew_pa_per_s=min(driver['slew_rate_bar_per_s'], params.max_step_bar / params.tick) * bar,
        command_timeout_s=driver['command_timeout'], safe_pa=driver['safe_pressure_bar'] * bar)
    channel_map = (load_channel_map(driver['channels_file']) if driver['channels_file']
                   else ChannelMap.default())
    return Setup(driver['backend'], options, limits, channel_map)


def check_protocol(protocol, limits):
    """Raise ValueError unless the protocol's pressures lie inside the limits."""
    for what, bar in (('--rest-bar', protocol.rest_bar), ('--step-bar', protocol.step_bar)):
        if not limits.min_pa <= bar * PA_PER_BAR <= limits.max_pa:
            raise ValueError(
                f'{what} {bar:g} is outside the pressure limits {limits.min_pa / PA_PER_BAR:g}'
                f'..{limits.max_pa / PA_PER_BAR:g} bar (min_pressure_bar, max_pressure_bar '
                "and the model's pressure_max_bar): choose a pressure inside them")


def result_doc(ident, protocol, run_s):
    """Return the machine-readable result (``commission.json``)."""
    def clean(value):
        return None if isinstance(value, float) and not math.isfinite(value) else value

    return {
        'passed': not ident.findings,
        'run_s': run_s,
        'protocol': asdict(protocol),
        'findings': [{'kind': f.kind, 'channels': list(f.channels), 'text': f.text}
                     for f in ident.findings],
        'channels': [{'name': r.name, **{k: clean(float(v)) if k != 'channel' else v
                                         for k, v in asdict(r).items()}}
                     for r in ident.channels],
        'response': np.round(ident.response, 4).tolist(),
    }


def report_text(ident, run_s):
    """Return the text report: the verdict, the findings, then a table of every channel."""
    lines = [f'tetrabot commission: {CHANNELS} channels in {run_s:.1f} s',
             'PASSED: every channel drives its own muscle and follows its steps' if
             not ident.findings else f'{len(ident.findings)} fault(s) found:']
    lines += [f'  - {f.text}' for f in ident.findings]
    lines += ['', 'channel  response  gain   offset bar  tau s   dead s  steady bar  '
              'leak bar/s  noise bar']
    for r in ident.channels:
        lines.append(f'{r.channel:2d} {r.name}  {r.response:8.2f}  {r.gain:5.3f}  '
                     f'{r.offset_bar:+10.3f}  {r.tau_s:6.3f}  {r.dead_time_s:6.3f}  '
                     f'{r.steady_error_bar:+10.3f}  {r.leak_bar_per_s:+10.3f}  '
                     f'{r.noise_bar:9.4f}')
    return '\n'.join(lines) + '\n'


def plot(path, record, protocol, ident):
    """Write the 12 step responses on one page: each channel's own step, every channel seen."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(4, 3, figsize=(11, 11), sharey=True)
    faulty = {k for f in ident.findings for k in f.channels}
    for k, ax in enumerate(axes.flat):
        up, down, end = protocol.step_times(k)
        mask = (record.t >= up - 0.3) & (record.t < end)
        t = record.t[mask] - up
        for j in range(CHANNELS):
            if j != k:
                ax.plot(t, record.measured[mask, j] / PA_PER_BAR, color='0.8', lw=0.6)
        ax.plot(t, record.commanded[mask, k] / PA_PER_BAR, 'k--', lw=1, label='commanded')
        ax.plot(t, record.measured[mask, k] / PA_PER_BAR, color='C3' if k in faulty else 'C0',
                lw=1.2, label='measured')
        r = ident.channels[k]
        ax.set_title(f'{k} {channel_name(k)}: tau {r.tau_s:.3f} s' if k not in faulty
                     else f'{k} {channel_name(k)}: FAULT', fontsize=9,
                     color='C3' if k in faulty else 'k')
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel('s after the step')
    for ax in axes[:, 0]:
        ax.set_ylabel('bar')
    fig.suptitle('step responses (grey: the other 11 channels during the same step)')
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def write_back(out, channel_map, ident):
    """
    Write the measured scaling and lag as parameter files; return their paths.

    ``channels.yaml`` is the channel map with each trusted channel's measured monitor
    range (the driver's ``channels_file``); ``regulators.yaml`` a params file with the
    measured lag for the mock (``mock.tau_s``, ``mock.dead_time_s``), the twin
    (``regulator_tau_s``, ``regulator_dead_time_s``) and the gait's lag compensation
    (``shaped_lag_s``).
    """
    out = Path(out)
    channels = out / 'channels.yaml'
    channels.write_text('# Channel map with the monitor scaling tetrabot commission measured.\n'
                        + yaml.safe_dump(channel_map_dict(measured_scaling(channel_map, ident)),
                                         sort_keys=False))
    tau, dead = (round(v, 4) for v in regulator_lag(ident))
    doc = {'/**/pressure_driver': {'ros__parameters': {
               'channels_file': str(channels.resolve()),
               'mock': {'tau_s': tau, 'dead_time_s': dead}}},
           '/**/twin': {'ros__parameters': {'regulator_tau_s': tau,
                                            'regulator_dead_time_s': dead}},
           '/**/gait_generator': {'ros__parameters': {'shaped_lag_s': min(tau, 0.5)}}}
    regulators = out / 'regulators.yaml'
    regulators.write_text(
        f'# Regulator lag tetrabot commission measured (median of {len(trusted(ident))} '
        'channels); load after the other params files.\n' + yaml.safe_dump(doc, sort_keys=False))
    return channels, regulators


def commission(backend, setup, protocol, out, clock=time.monotonic, sleep=time.sleep,
               progress=None, thresholds=Thresholds(), probe=None):
    """
    Run, identify, judge and write the report; return (Identification, paths, run_s).

    With ``probe`` (a motion sensor: the up direction in the hub frame) the motion pass
    (:mod:`.commission_motion`) adds its findings.
    """
    check_protocol(protocol, setup.limits)
    supervisor = Supervisor(setup.limits, clock())
    record = run_protocol(backend, supervisor, protocol, clock, sleep, progress, probe)
    run_s = float(record.t[-1])
    ident = identify(record.t, record.commanded, record.measured, protocol)
    judge(ident, thresholds)
    motion = None
    if probe is not None:
        from .commission_motion import motion_pass

        found, motion = motion_pass(record, protocol, setup.limits, ident.findings)
        ident.findings += found
    paths = write_report(out, record, protocol, ident, setup.channel_map, run_s, motion)
    return ident, paths, run_s


def write_report(out, record, protocol, ident, channel_map, run_s, motion=None):
    """Write every report file into ``out`` (``motion``: the motion pass's JSON); return them."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / 'commission.txt', out / 'commission.json', out / 'commission.csv',
             out / 'commission.png']
    paths[0].write_text(report_text(ident, run_s))
    doc = result_doc(ident, protocol, run_s)
    doc['motion'] = motion
    paths[1].write_text(json.dumps(doc, indent=1) + '\n')
    header = 't_s,' + ','.join([f'{channel_name(i)}_command_pa' for i in range(CHANNELS)] +
                               [f'{channel_name(i)}_measured_pa' for i in range(CHANNELS)])
    np.savetxt(paths[2], np.column_stack([record.t, record.commanded, record.measured]),
               delimiter=',', header=header, comments='', fmt='%.6g')
    plot(paths[3], record, protocol, ident)
    if trusted(ident):
        paths += write_back(out, channel_map, ident)
    return paths
