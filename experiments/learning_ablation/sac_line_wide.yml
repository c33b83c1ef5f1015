# Issue 27 (an off-policy learner that improves on its start): sac_line_zero_init.yml (SAC from scratch
# on the line, its actor started at the passive damper) exploring wide: target entropy 0 (about 0.24
# per action before the tanh at a mean near 0; -18, -3 per action, holds it at about 0.012 there) and
# the actor's initial log-std -1.4. At -18 the from-scratch SAC explored with a spread of 0.085 (median,
# before the tanh; experiments/actor_spread.py on sac_line_repeat5.yml's 30 k model) while it rode
# +8 % laterally: a critic that has seen few actions about the actor's cannot rank them. A wide
# behaviour policy shows it more.
# monorail train --algo sac --env MonorailLine-v1 --conf-file experiments/learning_ablation/sac_line_wide.yml --seed 0 --timesteps 60000 --eval-freq 12500 --eval-episodes 3 --save-freq 12500 --out runs/curves/sac_wide_s0 --no-progress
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
  n_timesteps: !!float 6e4
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  actor_init: {log_std: -1.4}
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
  policy_kwargs: "dict(net_arch=[64, 64])"
