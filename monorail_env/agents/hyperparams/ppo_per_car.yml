# PPO with one agent per car and shared weights (monorail_env.envs.per_car.PerCarVecEnv), for
# `monorail train --algo ppo --env MonorailTrain-v1 --conf-file agents/hyperparams/ppo_per_car.yml`
# (the `per_car` key is monorail train's; rl-zoo3 itself would not know it). Each car reads its own
# sensors, drives its own 6 dampers and is rewarded for its own comfort against the passive twin:
# 4 trains x 4 cars = 16 sub-envs. The learning rate and KL target keep each update small (the
# policy's std of 0.22 makes small changes of its mean large in KL). docs/learning.md: the ablation.
MonorailTrain-v1: &monorail-ppo-per-car
  per_car: true
  n_envs: 4
  n_timesteps: !!float 3e5     # train steps (SB3 counts 4x as many car-steps)
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  n_steps: 256                 # x 16 car sub-envs = 4096 car-steps per update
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

# The line task (MonorailLine-v1: windows of generated routes, the speed following each route's
# profile, every load case, classes A-C). The recipe of the shipped MonorailTrain-v1 policy
# (agents/pretrained/ppo_per_car_MonorailTrain-v1: passive-offset actions, D2 above the twin's
# penalised x100, the stabilizing-tyre imbalance observed, lateral comfort x4, each car's worst floor
# point) plus what a car's controller has on the line: its own route preview (route_preview_at:
# each_car), the train's speed and its car's mass (the line env's defaults).
MonorailLine-v1:
  <<: *monorail-ppo-per-car
  n_timesteps: !!float 6e5
  per_car:
    comfort_point_power: 8.0
  env_kwargs:
    action_mode: passive_offset
    d2_excess_weight: 100.0
    observe_stabilizing_imbalance: true
    comfort_weight_lateral: 4.0
    route_preview_at: each_car
    track_classes: [A, B, C]
