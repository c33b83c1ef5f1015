# Issue 27 (an off-policy learner that improves on its start): sac_line_composite_clone_freed_ent0.yml
# (the composite's vertical half cloned from ppo:default's, held 10 000 steps, then free, exploring
# at target entropy 0) with the advantage-weighted actor (agents/advantage_weighted.py; AWAC, Nair et
# al. 2020): after the hold each actor step fits the replayed actions, weighted by exp(A / std(A)),
# A = Q(s, a) - Q(s, mu(s)), at most 20, instead of climbing the critic's gradient. Freed, SAC's actor
# left the actions its critic had learned from and rode worse than its start at every checkpoint.
# The entropy coefficient no longer reaches that actor, so target_entropy does not set its spread
# (agents/advantage_weighted.py): 0.47 before the tanh at 62.5 k.
# monorail train --algo sac --env MonorailLine-v1 --conf-file experiments/learning_ablation/sac_line_composite_clone_awac.yml --seed 0 --out runs/line/sac_clone_awac_s0 --eval-freq 12500 --save-freq 12500 --no-progress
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
    d2_excess_weight: 0.0
    observe_stabilizing_imbalance: true
    comfort_weight_lateral: 4.0
    route_preview_at: each_car
    track_classes: [A, B, C]
  n_envs: 4
  n_timesteps: !!float 7.5e4
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  clone_from: {run: agents/pretrained/ppo_per_car_composite_MonorailLine-v1, steps: 2500, epochs: 30,
               log_std: -1.4, hold_steps: 10000}
  learning_starts: 8000
  buffer_size: 400000
  batch_size: 256
  gamma: 0.98
  tau: 0.01
  learning_rate: 1.0e-4
  train_freq: 1
  gradient_steps: 2
  ent_coef: 'auto_0.01'
  target_entropy: 0.0
  advantage_weighted: {temperature: 1.0, max_weight: 20.0}
  policy_kwargs: "dict(net_arch=[64, 64])"
