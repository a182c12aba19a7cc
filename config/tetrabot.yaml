# Model parameters of the soft tetrahedral robot: meanings and units in README.md, "Parameters".
/**:
  ros__parameters:
    limb_length: 0.24
    muscle_radius: 0.013
    gait_period_ticks: 100.0
    tick: 0.01
    rho_max: 0.12
    sigma_max: 0.12
    deadzone: 0.01
    rho_rate: 0.2
    pressure_gain_bar_per_m: 80.0
    pressure_offset_bar: 0.5
    pressure_min_bar: 0.0
    pressure_max_bar: 3.0
    pressure_map: common_mode
    max_step_bar: 0.1
    cog_shift_threshold: 0.1
    cog_shift_rho: 0.04
