# Ablation: as ppo_v1_per_car_lat4.yml with the passive_offset action (a force added to the passive
# damper's), in which skyhook is a linear function of the observations; the damping-ratio runs drifted
# to a static softening that made the lateral index worse.
# Ablation: one agent per car with shared weights (monorail_env.envs.per_car.PerCarVecEnv): each car
# reads its own sensors, drives its own 6 dampers and is rewarded for its own comfort, so a sample's
# advantage is not diluted by the other cars' exploration; 4 cars x 4 trains = 16 sub-envs.
MonorailTrain-v1:
  per_car: true
  env_kwargs:
    action_mode: passive_offset
    comfort_weight_lateral: 4.0
  n_envs: 4
  n_timesteps: !!float 2e5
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
