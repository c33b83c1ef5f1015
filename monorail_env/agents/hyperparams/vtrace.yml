# V-trace (`monorail train --algo vtrace`, monorail_env/agents/vtrace.py): the per-car PPO recipe of
# ppo_per_car.yml learning off policy. Each update passes over the last 4 rollouts (4 x 4096 car-steps,
# collected by up to three earlier policies), every step's return corrected to the current policy by
# V-trace (rho_bar = c_bar = 1, IMPALA's), 3 epochs in place of PPO's 10 so that each step is passed
# over about as often (up to 12 times against 10; target_kl may stop an update early). The line entry
# is experiments/learning_ablation/vtrace_line.yml's, whose from-scratch runs
# docs/control_operating_range.md reports.
MonorailTrain-v1: &monorail-vtrace-per-car
  per_car: true
  n_envs: 4
  n_timesteps: !!float 3e5     # train steps (SB3 counts 4x as many car-steps)
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  n_steps: 256                 # x 16 car sub-envs = 4096 car-steps per rollout
  batch_size: 512
  gamma: 0.98
  gae_lambda: 0.95             # V-trace's lambda
  learning_rate: 1.0e-4
  target_kl: 0.02
  ent_coef: 0.0
  clip_range: 0.2
  n_epochs: 3                  # passes over all 4 stored rollouts per update
  max_grad_norm: 0.5
  vf_coef: 0.5
  replay_rollouts: 4
  rho_bar: 1.0
  c_bar: 1.0
  policy_kwargs: "dict(log_std_init=-1.5, ortho_init=True, net_arch=dict(pi=[64, 64], vf=[64, 64]))"

MonorailLine-v1:
  <<: *monorail-vtrace-per-car
  n_timesteps: !!float 1.0e5
  per_car:
    comfort_point_power: 8.0
  env_kwargs:
    action_mode: passive_offset
    d2_excess_weight: 100.0
    observe_stabilizing_imbalance: true
    comfort_weight_lateral: 4.0
    route_preview_at: each_car
    track_classes: [A, B, C]
