# The D2 safety layer (monorail_env/agents/safety.py; `guarded:<controller>` in monorail evaluate):
# per car, the controller's action is blended towards the passive damper's while the car's measured
# stabilizing-tyre imbalance (|.| is D2, observe_stabilizing_imbalance) is high.
# [E] chosen, not sourced. D2's limit is 0.8 (the seed paper's overturning criterion). Chosen on the
# development seeds 4100000-02 of the reference line at AW0/AW3 (docs/control_operating_range.md,
# "A D2 safety layer") among (on, full, hold) = (0.6, 0.8, 1 s), (0.4, 0.6, 1 s), (0.45, 0.7, 2 s),
# (0.3, 0.6, 2 s): this one took the law's ΔD2 max at AW3 from +0.014 to +0.005 for 0.4 points of
# its lateral gain; a lower start cost more comfort for little more D2. The hold: a curve's
# quasi-static imbalance lasts seconds and a peak returns with the next beam irregularity.
d2_guard:
  d2_on: 0.45     # [E] the blend starts (a bogie's stabilizing-tyre load imbalance)
  d2_full: 0.7    # [E] fully passive
  hold_s: 2.0     # [E] s, the blend's hold after the imbalance falls
