# tetrabot tune: best of 67 evaluations (seed 0, 8 samples, 5 s): score -0.3750, start -1.5812
# tetrabot tune --gait docs/gaits/start.yaml --n 8 --seed 0 --evaluations 100 --jobs 2 --log docs/gaits/tune_log.jsonl -o docs/gaits/tuned.yaml (stopped after 67)
/**:
  ros__parameters:
    gait_profile: shaped
    shaped_tau_forward_ticks: 63.05707700529914
    shaped_tau_backward_ticks: 335.95790015076693
    shaped_tau_turn_ticks: 135.6232443873554
    shaped_beta: 0.6050401975308084
    shaped_beta_right: 0.0
    shaped_beta_turn: 0.0
    shaped_beta_turn_step: 0.0
    shaped_press: -0.5916785770530931
    shaped_lift: 0.9130658279913806
    shaped_stroke: 1.0
    shaped_duty: 0.5159697423734657
    shaped_lean_forward_rho: -0.07572319623766309
    shaped_lean_backward_rho: 0.07504588925752574
    shaped_stiffness_bar: -0.21945687269889713
    shaped_stiffness_stance_bar: 0.0
    shaped_curve_steer: 1.022650816102928
    shaped_lead_s: 0.015493217138215503
    shaped_lag_s: 0.0
