# Ablation: as ppo_v1_lr1e-4_kl.yml (one agent for the whole train, 24 actions) with the passive_offset action.
# The first v1 run (lr 3e-4, 10 epochs) moved the policy by approx_kl 0.12-0.35 per update (std 0.22
# in 24 dimensions makes small mean changes large in KL) and drifted away from passive.
#   monorail train --algo ppo --env MonorailTrain-v1 --conf-file experiments/learning_ablation/ppo_v1_lr1e-4_kl.yml \
#       --seed 0 --timesteps 200000 --subproc --eval-freq 25000 --eval-episodes 3 --out runs/ablation/<name>
MonorailTrain-v1:
  env_kwargs:
    action_mode: passive_offset
    comfort_weight_lateral: 4.0
  n_envs: 4
  n_timesteps: !!float 2e5
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  n_steps: 512
  batch_size: 256
  gamma: 0.98
  gae_lambda: 0.95
  learning_rate: 1.0e-4
  target_kl: 0.02
  ent_coef: 0.0
  clip_range: 0.2
  n_epochs: 10
  max_grad_norm: 0.5
  vf_coef: 0.5
  policy_kwargs: "dict(log_std_init=-1.5, ortho_init=True, net_arch=dict(pi=[128, 128], vf=[128, 128]))"
