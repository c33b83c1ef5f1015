# Straight - clothoid - R100 circular curve - clothoid - straight, banked into the curve.
layout: curve
lead_in_m: 150.0          # room for the four-car train (60 m) to settle before the transition
transition_m: 40.0        # [E] clothoid length
radius_m: 100.0           # [S] Chongqing main-line minimum radius, the paper's curve
arc_m: 120.0              # [E]
lead_out_m: 150.0
cant_rad: 0.0599          # [E] 6 % cross slope (atan 0.06); parameters.md: 36 km/h equilibrium at 0.4 m/s2
direction: left
beam_width_m: 0.85        # [S]
beam_height_m: 1.5        # [S]
sample_spacing_m: 0.25
