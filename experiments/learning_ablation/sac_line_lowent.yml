# Ablation (issue 27, SAC on the line): SB3's automatic entropy tuning with the target at -3 dim(A) = -18 instead of -dim(A): on the line the default target
# drove ent_coef from 0.01 to 0.2 within 50 k steps (experiments/sac_diagnosis.py) and the policy rode worse than passive.
MonorailLine-v1:
  per_car:
    comfort_point_power: 8.0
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
  learning_starts: 8000
  buffer_size: 400000
  batch_size: 256
  gamma: 0.98
  tau: 0.01
  learning_rate: 3.0e-4
  train_freq: 1
  gradient_steps: 4
  ent_coef: 'auto_0.01'
  target_entropy: -18.0
  policy_kwargs: "dict(net_arch=[64, 64])"
