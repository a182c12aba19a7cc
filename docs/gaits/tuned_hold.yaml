# docs/gaits/tuned.yaml with the heading hold of straight crawls (model/heading.py);
# the hold's gains set by hand from trial runs of 16 samples, then measured at N = 64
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
    heading_hold_gain: 1.5
    heading_hold_gain_backward: 1.5
    heading_ferry: 6.0
    heading_ferry_backward: 0.0
    heading_max_steer: 0.25
