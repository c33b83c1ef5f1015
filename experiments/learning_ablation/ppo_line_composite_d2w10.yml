# Issue 27 (the line's vertical floor, 6 %): ppo_line_composite_gated.yml with the D2-excess term
# weighted x10 instead of x100. The gated fine-tunes with the lateral comfort x4 and x1 each raised
# their return while their validation vertical rode worse and their validation D2 fell: the reward
# they climb is the D2 term's. The composite's D2 is below passive's on the line already.
# monorail train --algo ppo --env MonorailLine-v1 --conf-file experiments/learning_ablation/ppo_line_composite_d2w10.yml --seed 0 --out runs/line/ppo_comp_d2w10_s0 --save-freq 12500
MonorailLine-v1:
  init_from: agents/pretrained/ppo_per_car_composite_MonorailLine-v1
  per_car:
    comfort_point_power: 8.0
    comfort_relative: true
    residual:
      law: modal_skyhook
      residual_scale: 1.0
      law_dampers: lateral
      residual_dampers: vertical
      gate: {speed_kmh: [25.0, 40.0], curves: true, curve_radius_below_m: 250.0}
      gains:
        lateral: {c_sway: 7.8e+3, c_yaw: 6.4e+4, sway_point_below_floor_m: 1.1, c_min: 2.0e+3,
                  full_gain_speed_kmh: 60.0, curve_highpass_hz: 0.5, curve_lead_m: 10.0, curve_hold_s: 6.0}
        vertical: {c_bounce: 4.4e+4, c_pitch: 2.7e+4, c_roll: 2.5e+5, c_min: 1.5e+3,
                   full_gain_speed_kmh: 60.0, curve_highpass_hz: 0.5, curve_lead_m: 10.0, curve_hold_s: 6.0}
  n_envs: 4
  n_timesteps: !!float 1.5e5
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  n_steps: 256
  batch_size: 512
  gamma: 0.98
  gae_lambda: 0.95
  learning_rate: 1.0e-4
  target_kl: 0.02
  ent_coef: 0.0
  clip_range: 0.2
  n_epochs: 10
  max_grad_norm: 0.5
  vf_coef: 0.5
  policy_kwargs: "dict(log_std_init=-1.5, ortho_init=True, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
  env_kwargs:
    action_mode: passive_offset
    d2_excess_weight: 10.0
    observe_stabilizing_imbalance: true
    comfort_weight_lateral: 4.0
    route_preview_at: each_car
    track_classes: [A, B, C]
