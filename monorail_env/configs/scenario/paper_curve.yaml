# The paper's curving case (Tables 3 and 4, Figs. 11 and 12): transition - R100 - transition.
# The paper gives neither the speed nor the cant; 36 km/h is the speed at 0.4 m/s2 unbalanced
# lateral acceleration with 6 % cant (research note §1.3 [E]), the Chongqing curve practice.
n_cars: 4
speed_kmh: 36.0           # [E]
load_case: AW0
sim_dt_s: 0.001
duration_s: 40.0          # replaced by the time to run the whole route
record_rate_hz: 500.0
seed: 0
track_file: curve_r100
irregularity:
  psd: iso8608
  track_class: A
