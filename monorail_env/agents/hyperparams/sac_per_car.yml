# SAC with one agent per car and shared weights (see ppo_per_car.yml), for
# `monorail train --algo sac --env MonorailTrain-v1 --conf-file agents/hyperparams/sac_per_car.yml`.
# SB3 counts car-steps (16 per train step with 4 trains): learning_starts and the buffer are in those.
MonorailTrain-v1: &monorail-sac-per-car
  per_car: true
  n_envs: 4
  n_timesteps: !!float 1e5     # train steps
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
  policy_kwargs: "dict(net_arch=[64, 64])"

# The line task with the shipped PPO's recipe (ppo_per_car.yml's MonorailLine-v1): passive-offset
# actions (0 is the passive damper, where SAC's squashed Gaussian starts), D2 above the twin's
# penalised x100, the stabilizing-tyre imbalance observed, lateral comfort x4, each car's worst point,
# each car's own route preview.
MonorailLine-v1:
  <<: *monorail-sac-per-car
  n_timesteps: !!float 1.5e5
  per_car:
    comfort_point_power: 8.0
  env_kwargs:
    action_mode: passive_offset
    d2_excess_weight: 100.0
    observe_stabilizing_imbalance: true
    comfort_weight_lateral: 4.0
    route_preview_at: each_car
    track_classes: [A, B, C]
