# Issue 27 (an off-policy learner within reach of the PPO): TQC (sb3-contrib; truncated quantile
# critics, Kuznetsov et al. 2020), started at zero (actor_init, as
# sac_line_zero_init.yml) as a per-car residual on the tuned modal skyhook (per_car.residual, as
# ppo_line_residual.yml): the untrained policy is the law, not passive, and the relative-comfort
# reward of the PPO. What drifted in sac_line_zero_init (a growing critic loss moving the mean away
# from a good start) now moves the law's command by at most 0.5 of the force scale. SAC itself on
# this entry (sac_line_residual.yml, lateral x4) drifted from the law within 12.5 k steps (validation
# vertical 3.174 -> 3.266, lateral 2.446 -> 2.524 at 25 k): TQC drops the top 2 of each critic's 25
# quantiles against the critics' overestimation, and the comfort axes weigh alike (lateral x1) as
# relative to the twin they are on one scale.
# monorail train --algo tqc --env MonorailLine-v1 --conf-file experiments/learning_ablation/tqc_line_residual.yml --seed 0 --out runs/line/tqc_res_s0 --eval-freq 12500 --save-freq 12500
MonorailLine-v1:
  per_car:
    comfort_point_power: 8.0
    comfort_relative: true
    residual:
      law: modal_skyhook
      residual_scale: 0.5
      gains:
        lateral: {c_sway: 7.8e+3, c_yaw: 6.4e+4, sway_point_below_floor_m: 1.1, c_min: 2.0e+3,
                  full_gain_speed_kmh: 60.0, curve_highpass_hz: 0.5, curve_lead_m: 10.0, curve_hold_s: 6.0}
        vertical: {c_bounce: 4.4e+4, c_pitch: 2.7e+4, c_roll: 2.5e+5, c_min: 1.5e+3,
                   full_gain_speed_kmh: 60.0, curve_highpass_hz: 0.5, curve_lead_m: 10.0, curve_hold_s: 6.0}
  env_kwargs:
    action_mode: force
    observe_damper_state: true
    observe_velocity_estimate: true
    d2_excess_weight: 100.0
    observe_stabilizing_imbalance: true
    comfort_weight_lateral: 1.0
    route_preview_at: each_car
    track_classes: [A, B, C]
  n_envs: 4
  n_timesteps: !!float 6e4
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  actor_init: {log_std: -2.0}
  learning_starts: 8000
  buffer_size: 400000
  batch_size: 256
  gamma: 0.98
  tau: 0.01
  learning_rate: 1.0e-4
  train_freq: 1
  gradient_steps: 2
  ent_coef: 'auto_0.01'
  target_entropy: -18.0
  top_quantiles_to_drop_per_net: 2
  policy_kwargs: "dict(net_arch=[64, 64], n_quantiles=25, n_critics=2)"
