"""
The nidaqmx backend: setpoints as voltages on analog outputs (PCI-6704).

Backend channel ``k`` is the k-th channel of ``ao_channels`` (``Dev1/ao0:11`` by
default); each update is one on-demand write of every used channel, each within
its regulator's input range. With ``ai_channels`` set, the regulators' monitor
outputs are read back on those analog inputs (channel ``k`` again the k-th).
"""

import numpy as np

from .base import Backend, BackendUnavailable, Option
from .ni import call, import_nidaqmx, open_task, physical_channels


class NidaqmxBackend(Backend):
    """Regulator setpoints through NI-DAQmx analog outputs."""

    name = 'nidaqmx'
    options = {
        'ao_channels': Option('Dev1/ao0:11', 'analog outputs; backend channel k is the k-th'),
        'ai_channels': Option('', 'analog inputs of the monitor outputs (empty: no read-back)'),
        'ai_terminal_config': Option('RSE', 'analog input terminal configuration: RSE, NRSE, '
                                            'DIFF, PSEUDO_DIFF or DEFAULT'),
        'timeout_s': Option(1.0, 'write and read timeout', 's'),
    }

    def __init__(self, channel_map, ao_channels='Dev1/ao0:11', ai_channels='',
                 ai_terminal_config='RSE', timeout_s=1.0):
        super().__init__(channel_map)
        self._daq = nidaqmx = import_nidaqmx()
        self._timeout = timeout_s
        used = sorted(range(len(channel_map.backend_channel)),
                      key=lambda i: channel_map.backend_channel[i])
        self._order = np.array(used)  # physical index of each task channel
        backend = [channel_map.backend_channel[i] for i in used]
        ao_names = physical_channels(nidaqmx, ao_channels, channel_map.size, 'ao_channels')
        scaling = channel_map.scaling

        def add_ao(task):
            for phys, chan in zip(used, backend):
                task.ao_channels.add_ao_voltage_chan(
                    ao_names[chan], min_val=scaling[phys].input_min_v,
                    max_val=scaling[phys].input_max_v)

        self._ao = open_task(nidaqmx, add_ao, ao_channels)
        try:
            self._ai = self._open_monitor(ai_channels, ai_terminal_config, used, backend)
        except BackendUnavailable:
            self._ao.close()
            raise

    def _open_monitor(self, ai_channels, ai_terminal_config, used, backend):
        if not ai_channels:
            return None
        nidaqmx = self._daq
        try:
            terminal = nidaqmx.constants.TerminalConfiguration[ai_terminal_config]
        except KeyError:
            raise BackendUnavailable(
                f'nidaqmx.ai_terminal_config {ai_terminal_config!r} is not one of '
                f'{", ".join(nidaqmx.constants.TerminalConfiguration.__members__)}') from None
        ai_names = physical_channels(nidaqmx, ai_channels, self.channel_map.size, 'ai_channels')
        scaling = self.channel_map.scaling

        def add_ai(task):
            for phys, chan in zip(used, backend):
                task.ai_channels.add_ai_voltage_chan(
                    ai_names[chan], terminal_config=terminal,
                    min_val=min(0.0, scaling[phys].monitor_min_v),
                    max_val=scaling[phys].monitor_max_v)

        return open_task(nidaqmx, add_ai, ai_channels)

    def write(self, pressures_pa):
        """Write every setpoint as one on-demand analog output update."""
        volts = self.channel_map.to_volts(pressures_pa)[self._order]
        call(self._daq, 'analog output write', self._ao.write, [float(v) for v in volts],
             auto_start=True, timeout=self._timeout)

    def read(self):
        """Return measured pressures from the monitor inputs, or None without read-back."""
        if self._ai is None:
            return None
        sample = call(self._daq, 'analog input read', self._ai.read, timeout=self._timeout)
        volts = np.empty(len(self._order))
        volts[self._order] = np.atleast_1d(np.asarray(sample, dtype=float))
        return self.channel_map.from_monitor_volts(volts)

    def close(self):
        """Close the DAQmx tasks (outputs keep their last value)."""
        for task in (self._ao, self._ai):
            if task is not None:
                task.close()
