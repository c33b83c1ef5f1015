# The default policy of each algorithm: what `ppo:default` and `sac:default` name in `monorail evaluate`
# (monorail_env.agents.train.policy_folder). A folder of agents/pretrained/; change the line when a new
# default is shipped.
ppo: ppo_per_car_composite_MonorailLine-v1   # 0.10.0: the gated composite (the offset law laterally, a PPO vertically); 0.8.0-0.9.0: ppo_per_car_relative_MonorailLine-v1; 0.7.0: ppo_per_car_MonorailLine-v1; 0.4.0-0.6.0: ppo_per_car_MonorailTrain-v1
sac: sac_per_car_composite_clone_bc_MonorailLine-v1   # 0.13.0: the 0.12.0 recipe started from ppo:default's vertical half and held near it (a TD3+BC-form term); 0.12.0: sac_per_car_composite_nod2x_MonorailLine-v1, the 0.11.0 composite trained without the D2-excess term; 0.11.0: sac_per_car_composite_MonorailLine-v1 (the offset law laterally, a per-car SAC vertically, gated as ppo:default); 0.8.0-0.10.0: sac_per_car_MonorailLine-v1; until 0.7.0: sac_per_car_MonorailTrain-v1
