# The four-car train through transition - R100 curve - transition at 36 km/h (the paper's Table 3/4 case).
n_cars: 4
speed_kmh: 36.0           # [E] equilibrium speed at 0.4 m/s2 unbalanced lateral acceleration with 6 % cant
load_case: AW0
sim_dt_s: 0.001
duration_s: 40.0
record_rate_hz: 500.0
seed: 0
track_file: curve_r100
irregularity:
  psd: none
