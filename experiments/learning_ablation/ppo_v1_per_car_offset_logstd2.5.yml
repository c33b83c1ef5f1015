# Ablation: as ppo_v1_per_car_offset.yml (passive_offset action, one agent per car, lateral x4) with a
# quieter start, log_std_init -2.5 (action noise 0.08 instead of 0.22 of the force scale): a damper law
# is a fine adjustment of the passive force, and exploration noise of 0.22 F_scale rides worse than it.
MonorailTrain-v1:
  per_car: true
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
  policy_kwargs: "dict(log_std_init=-2.5, ortho_init=True, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
