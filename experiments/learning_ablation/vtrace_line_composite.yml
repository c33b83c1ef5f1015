# Issue 27 (an off-policy learner that improves on its start): ppo:default trained on by V-trace.
# Its start is ppo:default itself (init_from its folder: weights, log_std and observation statistics),
# in ppo:default's own loop: each car's lateral dampers on the offset law, its vertical dampers on the
# policy, with ppo:default's gains, roll term and gate, speed, curve and load (per_car as that
# folder's env_kwargs.json, key for key; tests/agents/test_vtrace.py checks it). The learner is
# vtrace_line.yml's: 3 epochs over the last 4 rollouts, V-trace-corrected (rho_bar = c_bar = 1).
# monorail train --algo vtrace --env MonorailLine-v1 --conf-file experiments/learning_ablation/vtrace_line_composite.yml --seed 0 --timesteps 100000 --eval-freq 25000 --eval-episodes 3 --save-freq 25000 --out runs/curves/vtrace_comp_s0 --no-progress
MonorailLine-v1:
  init_from: agents/pretrained/ppo_per_car_composite_roll_crush_MonorailLine-v1
  per_car:
    comfort_point_power: 8.0
    comfort_relative: true
    residual:
      law: modal_skyhook
      residual_scale: 1.0
      law_dampers: lateral
      residual_dampers: vertical
      gains:
        lateral: {c_sway: 7.8e+3, c_yaw: 6.4e+4, sway_point_below_floor_m: 1.1, c_min: 2.0e+3,
                  full_gain_speed_kmh: 60.0, curve_highpass_hz: 0.5, curve_lead_m: 10.0, curve_hold_s: 6.0}
        vertical: {c_bounce: 4.4e+4, c_pitch: 2.7e+4, c_roll: 2.5e+5, c_min: 1.5e+3,
                   full_gain_speed_kmh: 60.0, curve_highpass_hz: 0.5, curve_lead_m: 10.0, curve_hold_s: 6.0,
                   curve_relative_roll_Nspm: 3.6e+4}
      gate: {speed_kmh: [25.0, 40.0], curves: true, curve_radius_below_m: 250.0,
             load_weight: [1.0, 0.5], load_speed_kmh: [65.0, 75.0]}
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
