# Chongqing Line 3 type straddle-monorail car (Hitachi "Large" type), default parameter set.
#
# Source tags on every value:
#   [S] found in a cited source   [L] literature value, not re-read   [E] engineering estimate
# The values and their tags are copied from the project's research note on parameters
# (docs/parameters.md in this repository summarises it; original: "Parameters for a simulator of a
# Chongqing Line 3 type straddle monorail", sections 1.1-1.3, 4 and 5). Units are SI throughout.
# Heights are measured from the beam top (running surface); x forward, y left, z up.

car_body:
  head:
    length_over_couplers_m: 15.5        # [S] head car over couplers: Osaka 1000 / Kitakyushu 1000 (Hitachi Large type), docs/parameters.md §7
    mass_aw0_kg: 16800.0                # [E] middle-car 16.0 t plus about 0.8 t of cab equipment
    inertia_aw0_kgm2: [2.3e4, 3.6e5, 3.6e5]  # [E] roll, pitch, yaw; radii of gyration as the middle car, scaled to length
    cg_height_aw0_m: 1.9                # [E] above beam top, underfloor equipment in the skirts
    seats: 34                           # [E] seated passengers (AW1)
    passengers_aw3: 211                 # [S] head car crush load (CQ Line 2 first CNR cars)
    floor_length_m: 14.0                # [E] passenger floor length
  middle:
    length_over_couplers_m: 14.6        # [S] middle car over couplers: as the head car's, docs/parameters.md §7
    mass_aw0_kg: 16000.0                # [E] parameters §1.3: body 16.0 t
    inertia_aw0_kgm2: [2.2e4, 3.2e5, 3.2e5]  # [E] k_roll 1.17 m, k_pitch = k_yaw 4.5 m
    cg_height_aw0_m: 1.9                # [E]
    seats: 40                           # [E]
    passengers_aw3: 230                 # [S] middle car crush load
    floor_length_m: 13.5                # [E] parameters §1.3: AW3 passengers over 13.5 m x 2.8 m
  bogie_centre_distance_m: 9.6          # [L]
  floor_height_m: 1.13                  # [S] bottom of the car 1.13 m above the beam (monorails.org)
  floor_width_m: 2.8                    # [E]
  accelerometer_inboard_m: 0.0          # [E] floor points straight above the bogie centres
  passenger_mass_kg: 60.0               # [L] Chinese metro practice
  passenger_cg_above_floor_m: 1.0       # [E]
  aw2_standing_density_ratio: 0.6667    # [L] AW2 6 p/m2 against AW3 9 p/m2 standing
  # Flexible car body (issue 14's candidate mechanism, docs/fidelity.md "Flexible car body"): two rigid
  # halves joined at the car's centre by springs and dampers set from these first-mode frequencies and
  # damping ratios of the free body (monorail_env/vehicle/flexible.py). Off: no Chongqing Line 3 (or
  # Hitachi monorail) car-body modal test was found, so the rigid body stays the default.
  flexible:
    enabled: false                      # [E] off until a measured modal set for this car body is found
    vertical_bending_hz: 10.0           # [L] first vertical bending of light railway car bodies 7-12 Hz (Sage, J. Low Freq. Noise Vib. Act. Control 2024, doi:10.1177/14613484231220189); 10 Hz [E] inside it (the usual >= 10 Hz design target)
    vertical_bending_damping_ratio: 0.02  # [E] structural damping of car-body shells, 1-3 %
    torsion_hz: 13.0                    # [E] first torsion, typically a little above the first vertical bending
    torsion_damping_ratio: 0.02         # [E]
    lateral_bending_hz: 15.0            # [E] first lateral (horizontal) bending; the body is stiffer across than up
    lateral_bending_damping_ratio: 0.02  # [E]
    joint_hz: 120.0                     # [E] numerical: the halves' relative translation at the joint, above the ride band and stable at the 1 ms step
    joint_damping_ratio: 0.1            # [E] numerical

bogie:
  frame_mass_kg: 4840.0                 # [E] 5.8 t bogie (parameters §1.3) less 4 running, 4 guide, 2 stabilizing tyres
  frame_inertia_kgm2: [2.1e3, 3.7e3, 4.5e3]  # [E] roll, pitch, yaw; radii of gyration 0.66, 0.87, 0.96 m
  cg_height_m: 0.35                     # [E] parameters §1.3
  running_wheelbase_m: 1.5              # [L] running-axle spacing
  running_tyre_half_track_m: 0.25       # [E] twin tyres about 0.5 m apart on the 0.85 m beam top
  guide_wheelbase_m: 2.5                # [L] guide-wheel longitudinal spacing
  guide_tyre_height_m: -0.30            # [E] contact height on the upper beam sides
  stabilizing_tyre_height_m: -1.10      # [E] lower beam sides; guide and stabilizing about 0.8 m apart

tyres:
  running:
    radius_m: 0.503                     # [L] about 1006 mm outer diameter
    mass_kg: 150.0                      # [E] tyre, run-flat wheel and aluminium rim
    spin_inertia_kgm2: 20.0             # [E]
    radial_stiffness_Npm: 1.25e6        # [E] heavy-truck class at 50 kN, 1 MPa
    radial_damping_Nspm: 3.0e3          # [E] rubber hysteresis, about 3 % of critical for the bogie bounce
    preload_N: 0.0                      # running tyres carry the weight; no pre-load
    cornering_stiffness_Nprad: 2.5e5    # [E] heavy truck tyres at 50 kN: 1.7-2.9e5 N/rad
    longitudinal_slip_stiffness_N: 3.0e5  # [E] per unit slip ratio
    friction_coefficient: 0.7           # [E] rubber on dry concrete
    rolling_resistance_coefficient: 0.01  # [E] truck tyre on concrete
  guide:
    radius_m: 0.3825                    # [L] 0.73-0.8 m diameter
    mass_kg: 60.0                       # [E]
    spin_inertia_kgm2: 4.0              # [E]
    radial_stiffness_Npm: 1.0e6         # [E]
    radial_damping_Nspm: 2.0e3          # [E]
    preload_N: 15000.0                  # [E] see the note under stabilizing.preload_N
    cornering_stiffness_Nprad: 1.0e5    # [E] resists vertical sliding on the side face
    longitudinal_slip_stiffness_N: 1.0e5  # [E]
    friction_coefficient: 0.7           # [E]
    rolling_resistance_coefficient: 0.01  # [E]
  stabilizing:
    radius_m: 0.3825                    # [L]
    mass_kg: 60.0                       # [E]
    spin_inertia_kgm2: 4.0              # [E]
    radial_stiffness_Npm: 1.0e6         # [E]
    radial_damping_Nspm: 2.0e3          # [E]
    # [E] Pre-loads are picked so that contact on both sides stays closed under normal lateral loads
    # (research note §1.3; to be tuned against Zhang, Ji & Ren 2019). The note's first picks (guide
    # 8 kN, stabilizing 6 kN) do not do that in this model: the beam's sagitta over the 2.5 m guide
    # wheelbase on R = 100 m is 7.8 mm, which alone moves about 5 kN between the stabilizing tyres,
    # and the stabilizing tyres lost contact on R100 at 36 km/h and on class B at 80 km/h. 15/20 kN
    # are the round values that keep contact closed there (measured with this model, 2026-12-14).
    preload_N: 20000.0
    cornering_stiffness_Nprad: 1.0e5    # [E]
    longitudinal_slip_stiffness_N: 1.0e5  # [E]
    friction_coefficient: 0.7           # [E]
    rolling_resistance_coefficient: 0.01  # [E]
  slip_speed_floor_mps: 5.0             # [E] numerical: slip is divided by max(|v|, this); at 1 ms the hinged tyres (tyre_spin: mujoco) need it to stay stable, the kernel-integrated spins do not

secondary_suspension:
  air_spring_half_spacing_m: 0.95       # [E] lateral semi-spacing
  air_spring_height_m: 1.0              # [E] 0.65 m above the bogie CG
  air_spring_stiffness_aw0_Npm: [1.8e5, 1.8e5, 2.8e5]  # [E] longitudinal, lateral, vertical per spring (bounce 1.26 Hz)
  air_spring_damping_Nspm: [2.0e3, 2.0e3, 5.0e3]       # [E] orifice and bellows losses
  air_spring_load_levelling: true       # [E] vertical stiffness scales with the carried load (near-constant frequency)
  vertical_damper_half_spacing_m: 1.05  # [E] beside the air springs
  vertical_damper_height_m: 1.0         # [E]
  vertical_damper_damping_Nspm: 1.2e4   # [E] about 15 % of critical in bounce with 4 per car
  vertical_damper_blowoff_force_N: 8.0e3  # [E] relief valve
  lateral_damper_height_m: 0.9          # [E]
  lateral_damper_damping_Nspm: 3.0e4    # [E] parameters §4.3: semi-active range 2-80 kN s/m
  lateral_damper_blowoff_force_N: 1.0e4  # [E] F_max about 10 kN
  damper_post_blowoff_ratio: 0.1        # [E] slope after blow-off, as a fraction of the damping
  bump_stop_gap_m: 0.03                 # [E] lateral free play before the stop
  bump_stop_stiffness_Npm: 1.0e6        # [E]
  bump_stop_height_m: 1.0               # [E]
  traction_link_stiffness_Npm: 5.0e6    # [E] rubber-bushed centre pivot link
  traction_link_damping_Nspm: 5.0e4     # [E]
  traction_link_height_m: 0.6           # [E]

coupler:
  pivot_inset_m: 0.5                    # [E] pivot inside the car's over-coupler end; bar length = 2 x inset
  height_m: 1.05                        # [E] car underframe level (parameters §1.3)
  bar_mass_kg: 150.0                    # [E]
  bar_inertia_kgm2: [2.0, 12.5, 12.5]   # [E] axial, pitch, yaw
  clearance_m: 0.0015                   # [E] parameters §1.3: +-1.5 mm
  first_slope_Npm: 4.0e6                # [E] draft gear up to the knee
  knee_deflection_m: 0.020              # [E] deflection (from zero) where the second slope starts
  second_slope_Npm: 4.0e7               # [E]
  draft_gear_damping_Nspm: 5.0e4        # [E] acts while the gear is engaged
  joint_translational_stiffness_Npm: 2.0e7   # [E] rubber joint, stiff in translation
  joint_translational_damping_Nspm: 2.0e4    # [E]
  joint_rotational_stiffness_Nmprad: 1.0e4   # [E] rubber joint, soft in rotation (the rotary mechanism)
  joint_rotational_damping_Nmsprad: 2.0e2    # [E]
  joint_rotation_update: explicit       # [E] numerical: explicit (stable to about 3e6 N m/rad of bending at 1 ms), implicit (any stiffness) or auto (implicit only where explicit is unstable); docs/fidelity.md §2.2

# Inter-car (anti-)yaw dampers: per coupler a pair of longitudinal passive dampers between the two car
# bodies' facing ends at +-half_spacing_m, resisting relative yaw rate (stroke -+y times it) but not
# the held curving angle; optionally a lateral damper between the same ends (relative lateral motion
# of the two car ends). Candidate mechanisms of issue 14 (docs/fidelity.md 2.1), off by default:
# no monorail source for such a damper was found, so it stays absent unless one justifies it.
inter_car_damper:
  damping_Nspm: 0.0                     # [E] 0 = absent (no dampers in the model); railway inter-car yaw dampers are 1e5-1e6 [L, not re-read]
  lateral_damping_Nspm: 0.0             # [E] 0 = absent; one lateral damper per coupler between the same ends (docs/fidelity.md 2.1)
  half_spacing_m: 1.1                   # [E] at the end walls, inside the 2.98 m body width
  height_m: 1.05                        # [E] at the coupler height, so relative pitch about the bar strokes them little
  blowoff_force_N: null                 # [E] null = linear at every velocity (no relief valve)
  post_blowoff_ratio: 0.1               # [E] as the secondary dampers

# Tyre non-uniformity (issue 14, docs/fidelity.md §6), off by default: per tyre kind the amplitude
# (m) of harmonics 1, 2, ... of the radial run-out over one revolution, e = sum a_h cos(h theta + phi_h),
# theta = distance rolled / rolling radius, a random phase per tyre and harmonic from the scenario's
# seed. [] = a perfectly round tyre. A plausible first harmonic is 0.5 mm (1 mm peak to peak): workshop
# limits for the radial run-out of a mounted tyre are 1.0-1.6 mm peak to peak [L] (docs/parameters.md
# §2.3); no value was found for the monorail's tyres, whose out-of-round the Chongqing tests report [S].
tyre_nonuniformity:
  running_runout_harmonics_m: []        # [E] off; 0.5e-3 is within the service limits [L]
  guide_runout_harmonics_m: []          # [E] off
  stabilizing_runout_harmonics_m: []    # [E] off

traction:
  speed_gain_Nspm: 4.0e4                # [E] proportional gain of the train speed controller, per car
  integral_gain_Npm: 2.0e4              # [E] integral gain, per car
  max_tractive_force_per_car_N: 6.0e4   # [E] about 0.15 g at AW3

# Semi-active MR dampers that take over the lateral and vertical damper slots under control
# (parameters §4.2: Bingham model with a smooth sign; rail-size values [E], current 0-2 A).
mr_damper:
  lateral:
    viscous_off_Nspm: 2.0e3             # [E] c0 at zero current (parameters §4.2: 3-10 kN s/m range)
    viscous_on_Nspm: 8.0e3              # [E] c0 at full current
    yield_force_off_N: 300.0            # [E] f_c at zero current (0.3 kN)
    yield_force_max_N: 1.2e4            # [E] f_c at full current (12 kN)
    current_scale_A: 0.5                # [E] I0 of f_c(I) = f_c,max (1 - exp(-I/I0))
    max_current_A: 2.0                  # [E] I in [0, 2] A
    smoothing_velocity_mps: 0.01        # [E] v0 of tanh(v/v0), 0.005-0.01 m/s
    lag_time_constant_s: 0.02           # [E] current/field lag 10-30 ms
  vertical:
    viscous_off_Nspm: 1.5e3             # [E]
    viscous_on_Nspm: 6.0e3              # [E]
    yield_force_off_N: 200.0            # [E]
    yield_force_max_N: 6.0e3            # [E] vertical dampers are smaller than the lateral one
    current_scale_A: 0.5                # [E]
    max_current_A: 2.0                  # [E]
    smoothing_velocity_mps: 0.01        # [E]
    lag_time_constant_s: 0.02           # [E]

# Force actuators of the fully active mode (action_mode "active", issue 29 §2; the other modes do not
# use them): one per lateral and vertical damper slot, in parallel with the passive hydraulic damper.
# No source for a straddle monorail's active suspension was found; every value below is an estimate, tagged as such.
actuator:
  lateral:
    force_limit_N: 1.0e4                # [E] the lateral damper's blow-off force: the force the slot and its brackets are built for (the MR damper gives 12.8 kN at 0.1 m/s)
    stroke_limit_m: 0.03                # [E] the lateral bump stop's free play (secondary_suspension.bump_stop_gap_m)
    bandwidth_Hz: 10.0                  # [E] electromechanical (ball-screw) actuators of active rail secondary suspensions are built for the car-body modes (1-2 Hz) and the ride band; a 10 Hz first-order lag (16 ms) is a round value of that class, faster than the MR coil's 20 ms
    efficiency: 0.8                     # [E] motor, drive and screw of about 0.9-0.95 each; one value for motoring (P_e = P_m / 0.8) and regeneration (P_e = 0.8 P_m); copper losses at standstill are not modelled
    parallel_to_passive_damper: true    # [E] in parallel (fail-safe: the passive damper stays if the actuator fails); false replaces the damper
  vertical:
    force_limit_N: 8.0e3                # [E] the vertical damper's blow-off force, as the lateral
    stroke_limit_m: 0.04                # [E] a few cm of air-spring travel about the levelled height
    bandwidth_Hz: 10.0                  # [E] as the lateral
    efficiency: 0.8                     # [E] as the lateral
    parallel_to_passive_damper: true    # [E] as the lateral
