# Issue 27 (development, no held-out test): the second stage of ppo:default's chain, learned by V-trace.
# Its start is the 300 k-step from-scratch V-trace run of seed 0 (vtrace_line.yml; train it first with
# the command in docs/control_operating_range.md, "Two more V-trace tests"); it trains in ppo:default's
# loop (the law on the lateral dampers, the policy on the vertical ones, ppo:default's gains, roll term
# and gate), every key as vtrace_line_composite.yml but init_from.
# monorail train --algo vtrace --env MonorailLine-v1 --conf-file experiments/learning_ablation/vtrace_line_chain.yml --seed 0 --timesteps 100000 --eval-freq 12500 --eval-episodes 3 --save-freq 25000 --out runs/curves/vtrace_chain_s0 --no-progress
MonorailLine-v1:
  init_from: runs/curves/vtrace300_s0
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
