# Issue 27 (an off-policy learner that improves on its start): sac_line_zero_init.yml (SAC from
# scratch on the line, its actor started at the passive damper) with five critics instead of two.
# SB3's SAC takes the minimum over all its critics in the target: maxmin Q-learning (Lan et al.,
# ICLR 2020), whose number of critics sets how far the target's overestimation is pushed down. The
# diagnosis this answers: the from-scratch SAC's critic sits above the realised value in 18 of 24
# evaluations while its TD loss grows (docs/control_operating_range.md, "Learning curves on the
# reference line"). Everything else is sac_line_zero_init.yml's.
# monorail train --algo sac --env MonorailLine-v1 --conf-file experiments/learning_ablation/sac_line_maxmin5.yml --seed 0 --timesteps 100000 --eval-freq 12500 --eval-episodes 3 --save-freq 12500 --out runs/curves/sac_maxmin5_s0 --no-progress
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
  policy_kwargs: "dict(net_arch=[64, 64], n_critics=5)"
