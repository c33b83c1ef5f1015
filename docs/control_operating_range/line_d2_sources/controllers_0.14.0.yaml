# Gains of the classical semi-active laws (monorail_env/agents/classical.py), per damper, for the
# lateral and the vertical secondary dampers. Starting values: research note §4.3 [E] (lateral
# c_sky 40-80 kN s/m, c_min 2-5 kN s/m, F_max about 10 kN at 0.15 m/s); vertical scaled to the
# vertical dampers (12 kN s/m passive). `monorail tune` searches them per scenario.
passive:          # a linear damper realised by the MR damper (its hydraulic twin: 30 / 12 kN s/m)
  lateral: {c: 3.0e4}
  vertical: {c: 1.2e4}
skyhook_on_off:
  lateral: {c_min: 2.0e3, c_max: 8.0e4}
  vertical: {c_min: 1.5e3, c_max: 3.0e4}
skyhook:          # continuous, clipped; tuned on MonorailTrain-v0, 80 km/h, class B (tuning seeds
                  # 2000100-2000102, 12 s; never the evaluation seeds): a high vertical gain damps
                  # roll, which the lateral floor accelerations feel; started at 6.0e4 / 2.5e4
  lateral: {c_sky: 4.0e4, c_min: 2.0e3}
  vertical: {c_sky: 7.0e4, c_min: 1.5e3}
skyhook_active:   # the ideal skyhook with a relative damper, for the force actuators of action_mode "active"
                  # (issue 29 §2): the semi-active skyhook's gains (c_sky, and its c_min as c_rel), not
                  # tuned, so that the two differ only in the dissipativity clip (docs/active.md)
  lateral: {c_sky: 4.0e4, c_rel: 2.0e3}
  vertical: {c_sky: 7.0e4, c_rel: 1.5e3}
groundhook:
  lateral: {c_gnd: 3.0e4, c_min: 2.0e3}
  vertical: {c_gnd: 1.0e4, c_min: 1.5e3}
hybrid:           # alpha = 1 is skyhook, 0 groundhook
  lateral: {gain: 6.0e4, alpha: 0.7, c_min: 2.0e3}
  vertical: {gain: 2.5e4, alpha: 0.7, c_min: 1.5e3}
add:
  lateral: {c_min: 2.0e3, c_max: 8.0e4}
  vertical: {c_min: 1.5e3, c_max: 3.0e4}
sh_add:           # crossover 2 pi (1.5-2) Hz (Savaresi & Spelta 2007)
  lateral: {c_min: 2.0e3, c_max: 8.0e4, crossover_hz: 1.5}
  vertical: {c_min: 1.5e3, c_max: 3.0e4, crossover_hz: 1.5}
modal_skyhook:    # skyhook on the car body's modes: sway, yaw and roll (through a lever) with the lateral
                  # dampers; bounce, pitch and roll with the vertical ones. Tuned by coordinate search
                  # (the algorithm of `monorail tune --law modal_skyhook --search coordinate --objective
                  # lateral`; MonorailTrain-v0, 80 km/h, class B, AW0, tuning seeds 2000100-2000103,
                  # 20 s; never the evaluation seeds), 12 rounds from the per-damper skyhook's gains
                  # with single-gain scans first: yaw and roll matter, sway barely does. The search
                  # ended at c_roll 4.1e5 (on validation seeds 2000104-2000111: lateral -8.3 %,
                  # vertical -1.2 % but +0.3 % on one seed); 2.5e5 keeps the vertical index below
                  # passive on every validation seed (lateral -7.9 %, vertical -2.2 %)
                  # Over the operating range (0.6.0; docs/control_operating_range.md, development seeds
                  # 4100000-4100002, never the held-out ones): below 60 km/h every skyhook gain is
                  # scaled by speed / 60 km/h (at 20 km/h the 80 km/h gains rode worse than passive
                  # in 6 of 6 scenarios, a third of them better in 6 of 6), and near curves (10 m
                  # ahead of the car to 6 s after it) the velocities pass a 0.5 Hz second-order
                  # high-pass (the leaky estimates turn the curve's unbalanced acceleration into a
                  # "velocity" the skyhook fought: +16 % lateral on the R100 route, now -0.2 %)
  lateral: {c_sway: 7.8e+3, c_yaw: 6.4e+4, sway_point_below_floor_m: 1.1, c_min: 2.0e+3,
            full_gain_speed_kmh: 60.0, curve_highpass_hz: 0.5, curve_lead_m: 10.0, curve_hold_s: 6.0}
                  # Near curves (0.14.0) the vertical dampers also damp the body's roll relative to
                  # its bogie, 24 kN s/m (curve_relative_roll_Nspm): the R100 route's D2 maximum rose
                  # with the law; the largest of 0-100 kN s/m that kept every curved scenario 0.1 point
                  # inside the floor's margins on the development seeds 4100000-02
                  # (docs/control_operating_range.md, "Relative roll damping on curves")
  vertical: {c_bounce: 4.4e+4, c_pitch: 2.7e+4, c_roll: 2.5e+5, c_min: 1.5e+3,
             full_gain_speed_kmh: 60.0, curve_highpass_hz: 0.5, curve_lead_m: 10.0, curve_hold_s: 6.0,
             curve_relative_roll_Nspm: 2.4e+4}
