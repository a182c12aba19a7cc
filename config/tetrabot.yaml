# Model parameters of the soft tetrahedral robot (design.md section 1).
# One file for the library (tetrabot_ros.model.params.load_params) and every node
# (--ros-args --params-file config/tetrabot.yaml). SI units unless the name says.
/**:
  ros__parameters:
    limb_length: 0.24             # L, effective limb length [m]
    muscle_radius: 0.013          # r, centre line to muscle anchor [m]
    gait_period_ticks: 100.0      # tau, gait period in control ticks
    tick: 0.01                    # control tick [s] (100 Hz): period = tau * tick
    rho_max: 0.12                 # largest gait circle radius [m]
    sigma_max: 0.12               # joystick full deflection in sigma units [m]
    deadzone: 0.01                # D_dz, joystick deadzone in sigma units [m]
    rho_rate: 0.2                 # slew of each limb's gait radius [m/s]
    pressure_gain_bar_per_m: 80.0 # P = gain * l + offset
    pressure_offset_bar: 0.5      # pre-pressure of a straight limb
    pressure_min_bar: 0.0
    pressure_max_bar: 3.0
    max_step_bar: 0.1             # largest pressure change of any muscle per tick
    cog_shift_threshold: 0.1      # crawl radius above which limb 1 leans forward [m]
    cog_shift_rho: 0.04           # how far limb 1's tip leans toward travel [m]
