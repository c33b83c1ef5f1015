# A Chongqing Line 3 type straddle-monorail line: its operating rules, a fixed reference route for
# evaluation and the ranges of the seeded route generator for training (track/route.py).
# Tags: [S] sourced (docs/parameters.md gives the source), [L] literature value not re-read here,
# [E] estimate, with the reasoning beside it.
rules:
  line_speed_kmh: 80.0                      # [S] design maximum 80 km/h (parameters.md §1.1, §1.2: operating max ~75 km/h [L])
  unbalanced_lateral_acceleration_mps2: 0.4 # [S] Chinese urban-rail code, <= 0.4 m/s2 (parameters.md §1.1); [E] that it applies to the straddle beam
  traction_acceleration_mps2: 0.9           # [E] metro starting acceleration is typically 0.8-1.0 m/s2; the traction (60 kN/car) gives 1.45 m/s2 at AW3
  service_braking_mps2: 1.0                 # [E] typical metro service braking 1.0 m/s2 (emergency ~1.2-1.3)
  max_jerk_mps3: 0.8                        # [E] ATO jerk limit for standing passengers (metro practice ~0.75-1 m/s3); sets the profile's averaging window
  speed_margin_kmh: 2.0                     # [E] the ATO runs this far below each permitted speed (the speed controller's lag stays inside it)
  max_cant_rad: 0.0997                      # [E] atan(0.10): 10 % cross-slope, between curve_r100's 6 % and the 12 % parameters.md §1.3 computes; no published straddle maximum was found
  cant_design_speed_kmh: 60.0               # [E] each curve's cant balances 60 km/h (about the mean running speed between stations), capped at max_cant_rad
  cant_rate_radps: 0.035                    # [E] roll rate in a transition at the curve's speed (2 deg/s), a comfort limit of the usual railway kind
  lateral_jerk_mps3: 0.4                    # [E] rate of change of the unbalanced lateral acceleration in a transition (railway practice 0.3-0.5 m/s3)
  min_transition_m: 20.0                    # [E] shortest clothoid (curve_r100 uses 40 m)
  station_straight_m: 150.0                 # [E] platform for a 6-8 car Line 3 set (~90-120 m) plus run-in; a station stands on a straight
  stop_offset_m: 30.0                       # [E] the head car stops 30 m past the platform's middle (half a four-car train)
  min_episode_speed_kmh: 10.8               # [E] 3 m/s: windows start above it and end when the planned speed falls below it at a station

# The reference line: four stations and three runs of 1.1-1.45 km with curves of R 100-1 200 m,
# modelled on a central Line 3 section [E]. The main-line minimum radius of 100 m [S] (parameters.md
# §1.2) appears next to a station, as it does where the line threads the city; station spacing
# ~1.0-1.5 km [E] (Line 3 has about 45 stations on ~67 km [L]). The layout itself is an estimate,
# not a surveyed alignment: cants and transitions follow the rules above unless a curve sets them.
reference:
  name: chongqing_line3_reference
  elements:
    - station: A
    - straight: 120.0
    - curve: {radius_m: 100.0, arc_m: 60.0, direction: left}     # [E] a main-line minimum curve leaving the station
    - straight: 180.0
    - curve: {radius_m: 600.0, arc_m: 150.0, direction: right}   # [E]
    - straight: 250.0
    - curve: {radius_m: 300.0, arc_m: 90.0, direction: left}     # [E]
    - straight: 100.0
    - station: B
    - straight: 300.0
    - curve: {radius_m: 1200.0, arc_m: 250.0, direction: left}   # [E] a long flat curve at line speed
    - straight: 200.0
    - curve: {radius_m: 150.0, arc_m: 80.0, direction: right}    # [E] a sharp curve between stations
    - straight: 320.0
    - station: C
    - straight: 140.0
    - curve: {radius_m: 400.0, arc_m: 120.0, direction: right}   # [E]
    - straight: 380.0
    - curve: {radius_m: 800.0, arc_m: 160.0, direction: left}    # [E]
    - straight: 260.0
    - station: D

# The generator (track/route.generate_route): per route, the number of stations, then per run its
# length, and straights and curves drawn until it is reached.
generator:
  n_stations: [3, 4]              # [E] a few km per route: 2-3 runs
  run_length_m: [900.0, 1600.0]   # [E] station spacing ~1-1.5 km
  radius_m: [100.0, 1500.0]       # [S] 100 m main-line minimum (parameters.md §1.2); [E] 1 500 m upper end; drawn log-uniform
  arc_m: [30.0, 250.0]            # [E]
  straight_m: [60.0, 400.0]       # [E] tangents between curves (never shorter than a four-car train)
  curve_probability: 0.6          # [E] share of elements that are curves

# The vertical alignment (track/route.py; used where a line env is made with gradients=True, level
# otherwise). Grades are rise per run along the beam; each change of grade is a vertical curve of
# the radius below, centred on its point (at_m, arc length along the route). Stations stand on the
# level. The reference grades are an estimate [E] of a hilly Line 3 section, not a surveyed
# profile: climbs and descents up to the 6 % maximum. Five of the nine vertical curves overlap a
# plan curve's transitions, three of the changes centred on one (R100 leaving A, R300's exit before
# B, R400 leaving C; the R150 curve lies inside a vertical curve whole, the R800 all but its last
# 0.5 m), where running safety and
# vibration are worst ([S] Machines 10(9):724, 2022, docs/parameters.md).
gradients:
  vertical_curve_radius_m: 3000.0   # [E] 0.16 m/s2 of vertical acceleration at 80 km/h (v^2 / R), within metro comfort practice (0.1-0.3 m/s2)
  reference:
    - {at_m: 300.0, grade: 0.045}   # [E] climbing out of A through the R100 curve's entry transition
    - {at_m: 900.0, grade: -0.02}   # [E] a crest at line speed
    - {at_m: 1200.0, grade: 0.0}    # [E] level into B, on the R300 curve's exit transition
    - {at_m: 1650.0, grade: -0.06}  # [S] the 6 % maximum grade of the Hitachi Large type (docs/parameters.md §1.1)
    - {at_m: 2350.0, grade: 0.03}   # [E] a sag on the R150 curve, its transitions inside the vertical curve
    - {at_m: 2640.0, grade: 0.0}    # [E] level into C
    - {at_m: 3050.0, grade: 0.055}  # [E] climbing out of C through the R400 curve's entry transition
    - {at_m: 3700.0, grade: -0.03}  # [E] a crest at line speed over the R800 curve
    - {at_m: 3980.0, grade: 0.0}    # [E] level into D
  generator:
    grade: [-0.06, 0.06]            # [S] within the 6 % maximum grade (docs/parameters.md §1.1); drawn uniform
    sections_per_run: [1, 3]        # [E] one to three grades between stations
