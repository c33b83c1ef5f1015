# Issue 27 (an off-policy learner that improves on its start): the from-scratch per-car PPO recipe of
# the line (agents/hyperparams/ppo_per_car.yml's MonorailLine-v1 entry; every key alike but n_epochs) learning off
# policy: each update passes over the last 4 rollouts (4 x 4096 car-steps, collected by up to three
# earlier policies), corrected by V-trace (agents/vtrace.py; rho_bar = c_bar = 1, IMPALA's), 3 epochs
# instead of PPO's 10 so that each step is passed over about as often (up to 12 times against 10).
# monorail train --algo vtrace --env MonorailLine-v1 --conf-file experiments/learning_ablation/vtrace_line.yml --seed 0 --timesteps 100000 --eval-freq 25000 --eval-episodes 3 --save-freq 25000 --out runs/curves/vtrace_s0 --no-progress
MonorailLine-v1:
  per_car:
    comfort_point_power: 8.0
  n_envs: 4
  n_timesteps: !!float 1.0e5
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  n_steps: 256
  batch_size: 512
  gamma: 0.98
  gae_lambda: 0.95
  learning_rate: 1.0e-4
  target_kl: 0.02
  ent_coef: 0.0
  clip_range: 0.2
  n_epochs: 3
  max_grad_norm: 0.5
  vf_coef: 0.5
  replay_rollouts: 4
  rho_bar: 1.0
  c_bar: 1.0
  policy_kwargs: "dict(log_std_init=-1.5, ortho_init=True, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
  env_kwargs:
    action_mode: passive_offset
    d2_excess_weight: 100.0
    observe_stabilizing_imbalance: true
    comfort_weight_lateral: 4.0
    route_preview_at: each_car
    track_classes: [A, B, C]
