# Parameters of pressure_driver: --ros-args --params-file config/driver.yaml
# Pressures in bar as the names say; topics carry pascals (1 bar = 1e5 Pa).
/**/pressure_driver:
  ros__parameters:
    backend: mock                 # mock | nidaqmx | can
    executor: events              # events (rclpy EventsExecutor) | single
    command_depth: 10             # pressure/command queue (reliable): >= rate x longest stall
                                  # (10 = 0.1 s at 100 Hz; 100 for 1 kHz); drops in /diagnostics
    channels_file: ''             # '' = built-in map, identical to config/channels.yaml
    rate_hz: 50.0                 # re-write the last setpoints this often
    min_pressure_bar: 0.0         # commands outside [min, max] are refused whole
    max_pressure_bar: 3.0
    slew_rate_bar_per_s: 10.0     # per channel
    command_timeout: 0.5          # s; older commands -> ramp to the safe pressure, ERROR
    clock_timeout: 1.0            # s, wall; use_sim_time: /clock still this long -> wall clock
    safe_pressure_bar: 0.5        # the paper's pre-pressure; 0.0 vents
    max_write_errors: 5           # consecutive failed writes = backend lost (exit 1)
    diagnostics_rate_hz: 1.0
    tracking_tolerance_bar: 0.3   # measured this far from the setpoint ...
    tracking_timeout: 1.0         # ... for this long (s) = channel stuck (ERROR)
    mock:
      tau_s: 0.1                  # regulator time constant
      dead_time_s: 0.02
      output_min_v: -10.0         # 16-bit analog output / input range (PCI-6704 style)
      output_max_v: 10.0
      bits: 16
      record_path: ''             # append every write to this CSV (tests)
      fault: ''                   # '' | write_error | stuck | link_lost | a channel fault
      fault_after: 0              # good writes before the fault
      fault_count: 0              # write_error: failing writes (0 = all)
      stuck_channel: 0            # stuck: physical channel index
      # channel faults (docs/commissioning.md): swapped_outputs | swapped_monitors | dead |
      # slow | leak | noisy | monitor_gain, on fault_channel (and fault_other_channel)
      fault_channel: 0
      fault_other_channel: 1
      fault_size: 0.0             # slow: tau factor, leak: bar/s, noisy: bar rms; 0 = default
    nidaqmx:
      ao_channels: Dev1/ao0:11    # PCI-6704 voltage outputs
      ai_channels: ''             # monitor read-back, e.g. Dev2/ai0:11 ('' = none)
      ai_terminal_config: RSE
      timeout_s: 1.0
    can:
      interface: socketcan
      channel: can0
      bitrate: 0                  # 0 = as configured with `ip link`
      setpoint_id: 512            # 0x200..0x203
      status_id: 640              # 0x280..0x283
      status_timeout_s: 0.5
      simulate_board: false
