# Ablation: as ppo_v1_per_car_offset_worstpoint.yml (one agent per car, the worst floor point's comfort)
# with the D2 penalty starting at 0.4 instead of 0.6: the runs before raised the largest D2 over the
# evaluation beams a little above passive's (0.46-0.51 against 0.445) where the reward did not see it.
MonorailTrain-v1:
  per_car:
    comfort_point_power: 8.0   # towards each car's worst floor point, as its Sperling index
  env_kwargs:
    action_mode: passive_offset
    d2_threshold: 0.4   # the D2 penalty from 0.4 up (v1: 0.6), below which passive runs on class B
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
