# Ablation: as ppo_v1_per_car_offset.yml (passive_offset action, one agent per car, lateral x4) with each
# car's comfort taken as a power mean (power 8) of its three floor points instead of their mean: a car's
# Sperling index is its worst point's, and the mean-trained policies beat the modal skyhook at the centre
# and rear points and lose to it at the front one (lateral 2.43 against 2.40 there; eval seeds 2000000-01).
MonorailTrain-v1:
  per_car:
    comfort_point_power: 8.0   # towards each car's worst floor point, as its Sperling index
  env_kwargs:
    action_mode: passive_offset
    comfort_weight_lateral: 4.0
  n_envs: 4
  n_timesteps: !!float 3e5
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  n_steps: 256            # x 16 car sub-envs = 4096 car-steps per update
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
