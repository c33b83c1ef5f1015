# Issue 27 (beat the law, keep its curves): one PPO agent per car that corrects the tuned modal
# skyhook on its own six dampers (per_car.residual; agents/residual.py LawResidual): the train's
# action is clip(law + 0.5 * residual, -1, 1). With a zero residual it is the law, and PPO's initial
# mean is near zero (ortho init, gain 0.01), so training starts where the law rides: the law's
# lateral gain at speed and its curve-proof velocity filters, which the passive-offset PPO never
# matched. Rewarded as the relative-comfort fine-tune (agents/pretrained/ppo_per_car_relative_...):
# each car's comfort relative to its passive twin's, D2 above the twin's x100, lateral x4.
# This variant commands the law and its residual as an offset on the passive damper's force
# (action_mode passive_offset; agents/classical.py OFFSET_MODES): the damper's passive part then
# follows the instant's velocity instead of the last 10 ms sample, and the law alone rides better
# on every development scenario tried (80 km/h B AW0: lateral -10.0 against -7.8 %).
# The gains are pinned (agents/controllers.yaml's modal_skyhook at 0.8.0) so later edits of that
# file do not change what this policy corrects.
# monorail train --algo ppo --env MonorailLine-v1 --conf-file experiments/learning_ablation/ppo_line_residual_offset.yml --seed 0 --out runs/line/ppo_res_offset_s0
MonorailLine-v1:
  per_car:
    comfort_point_power: 8.0
    comfort_relative: true
    residual:
      law: modal_skyhook
      residual_scale: 0.5
      gains:
        lateral: {c_sway: 7.8e+3, c_yaw: 6.4e+4, sway_point_below_floor_m: 1.1, c_min: 2.0e+3,
                  full_gain_speed_kmh: 60.0, curve_highpass_hz: 0.5, curve_lead_m: 10.0, curve_hold_s: 6.0}
        vertical: {c_bounce: 4.4e+4, c_pitch: 2.7e+4, c_roll: 2.5e+5, c_min: 1.5e+3,
                   full_gain_speed_kmh: 60.0, curve_highpass_hz: 0.5, curve_lead_m: 10.0, curve_hold_s: 6.0}
  n_envs: 4
  n_timesteps: !!float 4e5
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
  n_epochs: 10
  max_grad_norm: 0.5
  vf_coef: 0.5
  policy_kwargs: "dict(log_std_init=-1.5, ortho_init=True, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
  env_kwargs:
    action_mode: passive_offset
    observe_damper_state: true
    observe_velocity_estimate: true
    d2_excess_weight: 100.0
    observe_stabilizing_imbalance: true
    comfort_weight_lateral: 4.0
    route_preview_at: each_car
    track_classes: [A, B, C]
