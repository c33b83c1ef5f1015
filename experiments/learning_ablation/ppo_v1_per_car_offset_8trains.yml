# Ablation: as ppo_v1_per_car_offset.yml (passive_offset action, one agent per car, lateral x4) with twice
# the trains per update (8 trains x 4 cars = 32 sub-envs, 8192 car-steps per update, batch 1024) and twice
# the steps: each update sees twice as many beams, which the run-to-run spread of the 4-train runs
# (-6.4 ... -7.3 % lateral on the evaluation beams) suggests is what they lack.
MonorailTrain-v1:
  per_car: true
  env_kwargs:
    action_mode: passive_offset
    comfort_weight_lateral: 4.0
  n_envs: 8
  n_timesteps: !!float 6e5
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  n_steps: 256            # x 32 car sub-envs = 8192 car-steps per update
  batch_size: 1024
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
