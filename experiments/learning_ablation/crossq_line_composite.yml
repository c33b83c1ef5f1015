# Issue 27 (the off-policy floors): CrossQ (sb3-contrib; Bhatt et al. 2024, "CrossQ: batch
# normalization in deep RL for greater sample efficiency and simplicity") in SAC's place in
# sac_line_composite.yml: no target networks, batch-renormalised critics, the actor updated every
# third critic step. The SAC composite's vertical half learned little and drifted while its
# critic's TD loss grew; CrossQ's critic is the one change. Everything else is sac_line_composite.yml's
# (the lateral dampers on the offset law, the vertical on a per-car actor started at zero = passive,
# ppo:default's gate in the loop, the composite's reward), but CrossQ's own learning rate (1e-3) and
# Adam betas (0.5, 0.999); its critics 256 wide (the CrossQ paper: 256 already works; the default
# 1024 is four times the cost on the 2 cores).
# monorail train --algo crossq --env MonorailLine-v1 --conf-file experiments/learning_ablation/crossq_line_composite.yml --seed 0 --out runs/line/crossq_comp_s0 --eval-freq 12500 --save-freq 12500
MonorailLine-v1:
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
  env_kwargs:
    action_mode: passive_offset
    d2_excess_weight: 100.0
    observe_stabilizing_imbalance: true
    comfort_weight_lateral: 4.0
    route_preview_at: each_car
    track_classes: [A, B, C]
  n_envs: 4
  n_timesteps: !!float 7.5e4
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  actor_init: {log_std: -2.0}
  learning_starts: 8000
  buffer_size: 400000
  batch_size: 256
  gamma: 0.98
  learning_rate: 1.0e-3
  policy_delay: 3
  train_freq: 1
  gradient_steps: 2
  ent_coef: 'auto_0.01'
  target_entropy: -18.0
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], qf=[256, 256]))"
