# Issue 27 (an off-policy learner that improves on its start): sac_line_zero_init.yml (SAC from scratch
# on the line, its actor started at the passive damper) deciding every 50 ms instead of every 10 ms
# (ctrl_dt 0.05: each action held over five of the 10 ms steps), gamma 0.9 per decision so that the
# horizon is the same 0.5 s (0.98^5 = 0.904). A Q-function's dependence on the action shrinks with the
# control step while its dependence on the state does not (Tallec, Blier & Ollivier, ICML 2019): one
# 10 ms lateral action moves the rest of an episode's return by 2-4 against a per-step reward spread
# of 2.07 and a seed-to-seed spread of 492 (docs/learning/signal/summary.md). learning_starts is the
# same 100 s of driving. Everything else is sac_line_zero_init.yml's.
# monorail train --algo sac --env MonorailLine-v1 --conf-file experiments/learning_ablation/sac_line_repeat5.yml --seed 0 --timesteps 30000 --eval-freq 5000 --eval-episodes 3 --save-freq 5000 --out runs/curves/sac_repeat5_s0 --no-progress
MonorailLine-v1:
  per_car:
    comfort_point_power: 8.0
  env_kwargs:
    action_mode: passive_offset
    ctrl_dt: 0.05
    d2_excess_weight: 100.0
    observe_stabilizing_imbalance: true
    comfort_weight_lateral: 4.0
    route_preview_at: each_car
    track_classes: [A, B, C]
  n_envs: 4
  n_timesteps: !!float 3e4
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  actor_init: {log_std: -2.0}
  learning_starts: 2000
  buffer_size: 400000
  batch_size: 256
  gamma: 0.9
  tau: 0.01
  learning_rate: 1.0e-4
  train_freq: 1
  gradient_steps: 2
  ent_coef: 'auto_0.01'
  target_entropy: -18.0
  policy_kwargs: "dict(net_arch=[64, 64])"
