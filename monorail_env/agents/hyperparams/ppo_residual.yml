# Residual PPO on top of the tuned modal skyhook law (monorail_env/agents/residual.py): the law drives
# every damper, the learned correction only the lateral ones (8 actions instead of 24):
#   monorail train --algo ppo --env MonorailTrain-v0 --conf-file agents/hyperparams/ppo_residual.yml --seed 1
# rl-baselines3-zoo format; env_wrapper is the zoo key for a wrapper class with its kwargs. The
# lateral comfort term is weighted 3x: the lateral weighted mean square is about a fifth of the
# vertical one, so with equal weights the reward hardly sees the lateral index.
# Chosen on validation seeds 2000104-2000111 (80 km/h, class B; mean lateral Sperling against the
# modal skyhook alone) among: this entry (+0.14 %); 300k steps on every damper, lr 1e-4 (+0.34 %);
# 400k steps on the lateral dampers, lr 3e-4 (+0.45 %); SAC, 250k steps on the lateral dampers
# (+3.9 %). None of them improves on the law it corrects.
MonorailTrain-v0:
  n_envs: 4
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  n_steps: 1024
  batch_size: 512
  gamma: 0.95
  gae_lambda: 0.92
  learning_rate: 2.0e-4
  ent_coef: 0.0
  clip_range: 0.1
  n_epochs: 10
  max_grad_norm: 0.5
  vf_coef: 0.5
  policy_kwargs: "dict(log_std_init=-2.5, ortho_init=True, net_arch=dict(pi=[128, 128], vf=[128, 128]))"
  env_wrapper:
    monorail_env.agents.residual.ResidualWrapper:
      law: modal_skyhook
      residual_scale: 0.3
      residual_dampers: lateral
      gains:              # pinned: the tuned modal skyhook of agents/controllers.yaml
        lateral: {c_sway: 7800.0, c_yaw: 64000.0, sway_point_below_floor_m: 1.1, c_min: 2000.0}
        vertical: {c_bounce: 44000.0, c_pitch: 27000.0, c_roll: 250000.0, c_min: 1500.0}
  env_kwargs:
    controlled_dampers: all
    observe_damper_state: true
    observe_velocity_estimate: true
    track_class: B
    comfort_weight_lateral: 3.0
