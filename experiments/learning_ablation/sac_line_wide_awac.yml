# Issue 27 (an off-policy learner that improves on its start): sac_line_wide.yml (SAC from scratch on
# the line, its actor started at the passive damper, exploring at target entropy 0) with the
# advantage-weighted actor (agents/advantage_weighted.py; AWAC, Nair et al. 2020): each actor step
# fits the replayed actions, weighted by exp(A / std(A)), A = Q(s, a) - Q(s, mu(s)), at most 20,
# instead of climbing the critic's gradient. The entropy coefficient no longer reaches that actor, so
# target_entropy does not set its spread (agents/advantage_weighted.py): 0.83 before the tanh by 100 k.
# monorail train --algo sac --env MonorailLine-v1 --conf-file experiments/learning_ablation/sac_line_wide_awac.yml --seed 0 --timesteps 100000 --eval-freq 12500 --eval-episodes 3 --save-freq 12500 --out runs/curves/sac_wide_awac_s0 --no-progress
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
  advantage_weighted: {temperature: 1.0, max_weight: 20.0}
  policy_kwargs: "dict(net_arch=[64, 64])"
