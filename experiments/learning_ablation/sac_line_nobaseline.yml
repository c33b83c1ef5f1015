# Issue 27 (an off-policy learner that improves on its start): sac_line_zero_init.yml (SAC from scratch
# on the line, its actor started at the passive damper) with the comfort measured on its own, not
# against the passive twin (comfort_baseline: none; d2_excess_weight 0, since the excess needs the
# twin). The twin's mean squares are a term of every TD target that no action moves and no input of
# the critic sees (the twin's own state), so the critic must fit them as noise; the from-scratch
# critic's TD loss grew to 273 - 3 144 with two or five critics (sac_diagnosis_maxmin5). With the
# twin gone the per-step reward is a function of the controlled train's state, which the critic reads.
# monorail train --algo sac --env MonorailLine-v1 --conf-file experiments/learning_ablation/sac_line_nobaseline.yml --seed 0 --timesteps 100000 --eval-freq 12500 --eval-episodes 3 --save-freq 12500 --out runs/curves/sac_nobaseline_s0 --no-progress
MonorailLine-v1:
  per_car:
    comfort_point_power: 8.0
  env_kwargs:
    action_mode: passive_offset
    comfort_baseline: none
    d2_excess_weight: 0.0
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
  policy_kwargs: "dict(net_arch=[64, 64])"
