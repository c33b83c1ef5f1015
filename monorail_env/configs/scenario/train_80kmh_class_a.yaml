# The passive four-car train at 80 km/h on a class-A beam (the demo's scenario).
n_cars: 4
speed_kmh: 80.0           # [S] Chongqing Line 3 maximum speed
load_case: AW0
sim_dt_s: 0.001
duration_s: 20.0
record_rate_hz: 500.0
seed: 0
track_file: straight_3km
irregularity:
  psd: iso8608
  track_class: A          # "good PC beam", geometric mean of ISO 8608 class A
