# Issue 27 (an off-policy learner that improves on its start): TD3 (Fujimoto, van Hoof & Meger 2018)
# from scratch on the line, its deterministic actor started at the passive damper (actor_init {}),
# exploring by a fixed N(0, 0.2) on every action. TD3 was made against what the from-scratch SACs
# here show: an actor that climbs its critic's errors. Its actor updates every second critic update
# (policy_delay 2), and its target smooths the critic over actions (target noise 0.2, clipped at 0.5),
# so the actor cannot follow a narrow peak of the critic between the actions it has seen. The
# environment, reward, network and step budget are sac_line_zero_init.yml's.
# monorail train --algo td3 --env MonorailLine-v1 --conf-file experiments/learning_ablation/td3_line.yml --seed 0 --timesteps 60000 --eval-freq 12500 --eval-episodes 3 --save-freq 12500 --out runs/curves/td3_s0 --no-progress
MonorailLine-v1:
  per_car:
    comfort_point_power: 8.0
  env_kwargs:
    action_mode: passive_offset
    d2_excess_weight: 100.0
    observe_stabilizing_imbalance: true
    comfort_weight_lateral: 4.0
    route_preview_at: each_car
    track_classes: [A, B, C]
  n_envs: 4
  n_timesteps: !!float 6e4
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  actor_init: {}
  noise_type: normal
  noise_std: 0.2
  learning_starts: 8000
  buffer_size: 400000
  batch_size: 256
  gamma: 0.98
  tau: 0.01
  learning_rate: 1.0e-4
  train_freq: 1
  gradient_steps: 2
  policy_delay: 2
  target_policy_noise: 0.2
  target_noise_clip: 0.5
  policy_kwargs: "dict(net_arch=[64, 64])"
