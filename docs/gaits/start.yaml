# The tuner run's starting point: candidate C of docs/gait_search.md (backward at
# tau 400) with the front limb steering in curves
/**:
  ros__parameters:
    gait_profile: shaped
    shaped_tau_backward_ticks: 400.0
    shaped_curve_steer: 1.0
