# The paper's straight-beam comparison (Figs. 9 and 10): passive suspension, AW0, the same beam
# realisation under the single car and the train. n_cars, speed_kmh, seed and duration_s are set
# per run by `monorail reproduce` (monorail_env/reproduction/plan.py).
n_cars: 4
speed_kmh: 80.0
load_case: AW0            # [E] the paper does not state the load case
sim_dt_s: 0.001
duration_s: 40.0
record_rate_hz: 500.0     # PSDs to 250 Hz: the paper's peaks reach 63 Hz
settle_time_s: 2.0
seed: 0
track_file: straight_3km
irregularity:
  psd: iso8608            # the paper fits alpha/beta/n (its Table 1, not given); ISO 8608 class A stands in
  track_class: A
