# Parameters of daq_joystick: --ros-args --params-file config/daq_joystick.yaml
# axis = (volts - centre_v) / span_v, held in [-1, 1]; the trimpots give 1..5 V.
# A reading that is NaN or beyond centre_v +- (span_v + margin_v) is refused (no Joy).
/**/daq_joystick:
  ros__parameters:
    source: mock                  # nidaqmx (the console's PCI-6221) | mock
    rate_hz: 50.0
    frame_id: joystick
    margin_v: 0.25                # V beyond centre_v +- span_v before a sample is refused
    diagnostics_rate_hz: 1.0      # /diagnostics: one status per trimpot
    x: {centre_v: 3.0, span_v: 2.0, invert: false}
    y: {centre_v: 3.0, span_v: 2.0, invert: false}
    mock:
      pattern: circle             # centre | circle | sweep | forward | press
      file: ''                    # CSV of t,vx,vy,switch rows (overrides pattern), looped
      period_s: 4.0
      centre_v: 3.0
      amplitude_v: 2.0
    nidaqmx:
      ai_channels: Dev1/ai0:1     # x, y trimpots
      di_line: Dev1/port0/line0   # push switch
      ai_terminal_config: RSE
      switch_active_low: true
