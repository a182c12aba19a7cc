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
    gait_profile: paper
    shaped_tau_forward_ticks: 100.0
    shaped_tau_backward_ticks: 100.0
    shaped_tau_turn_ticks: 100.0
    shaped_beta: 0.0
    shaped_beta_right: 0.0
    shaped_beta_turn: 0.0
    shaped_beta_turn_step: 0.0
    shaped_press: 0.0
    shaped_lift: 1.0
    shaped_stroke: 1.0
    shaped_duty: 0.5
    shaped_lean_forward_rho: 0.0
    shaped_lean_backward_rho: 0.0
    shaped_stiffness_bar: 0.0
    shaped_stiffness_stance_bar: 0.0
    shaped_curve_steer: 0.0
    shaped_lead_s: 0.0
    shaped_lag_s: 0.0
    heading_hold_gain: 0.0
    heading_hold_gain_backward: 0.0
    heading_ferry: 0.0
    heading_ferry_backward: 0.0
    heading_max_steer: 0.5
    tumble_rho: 0.17             # [m] tumble: the pushing and edge limbs' bend (docs/tumble.md)
