"""The [E] (estimated) values of the default vehicle that ``monorail sensitivity`` varies, with the
plausible range and reason of each, their Morris groups, and the [E] values it leaves out and why.

Every [E]-tagged value of ``configs/vehicle/chongqing_line3.yaml`` is either in ``PARAMETERS`` or in
``EXCLUDED`` (``tests/analysis/test_sensitivity_ranges.py`` parses the file's tags and fails on one
that is neither). The first 18 entries are the former screen (``CORE``), ranges unchanged; the
others were added so that the screen covers every estimate. Where many values share one reason,
their range follows a rule of the group (stiffness and damping estimates x/÷ 2, masses and
inertias x0.7-1.3, attachment heights +-0.1 m) stated in ``GROUPS``.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Parameter:
    """One [E] value: where it is in the vehicle file, its range, its Morris group and why."""

    path: str  # "section.key", "section.key[i]" or "section.key[i,j]" (list entries); "|" joins several
    low: float
    high: float
    why: str
    log: bool = True  # sampled uniformly in log (stiffness, damping) or linearly (masses, geometry)
    factor: bool = False  # low..high scale the default values (several values moved together) instead
    group: str = ""

    @property
    def paths(self) -> list[str]:
        return self.path.split("|")


#: The Morris groups (name: the reason its members share); members move together in the grouped screen.
GROUPS: dict[str, str] = {
    "body_inertia": "car-body inertias: radii of gyration scaled from a steel-wheel metro car (parameters §1.3, "
                    "§7 row 16)",
    "body_mass": "car-body tare mass and CG height: built from the 16 t body of parameters §1.3; the Hitachi Large "
                 "type's published car masses (§7 row 13) put the bodies at or below the default",
    "bogie_mass": "bogie frame mass properties: the 5.8 t bogie less its tyres, radii of gyration estimated",
    "bogie_geometry": "tyre contact positions on the 850 mm x 1500 mm beam, from no drawing: +-20 % / +-0.1 m",
    "running_tyre_vertical": "running-tyre radial stiffness and damping (heavy-truck class, no test data read)",
    "running_tyre_horizontal": "running-tyre cornering and slip stiffness (heavy-truck class at 50 kN)",
    "guide_tyres": "guide tyres: a smaller truck class and a pre-load picked to keep contact (no value found, §7)",
    "stabilizing_tyres": "stabilizing tyres: as the guide tyres, lower on the beam side",
    "tyre_inertia": "tyre, wheel and rim masses and spin inertias: the build is unknown, x0.7-1.3",
    "tyre_friction": "rubber on concrete: friction wet 0.5 to dry 0.8, rolling resistance of truck tyres 0.007-0.015",
    "air_spring_vertical": "air-spring vertical stiffness and losses (car-body bounce 1.0-1.5 Hz)",
    "air_spring_horizontal": "air-spring shear stiffness and losses (steel-wheel analogues within 20 %, §7 row 7)",
    "secondary_geometry": "secondary attachment points (spacings and heights) from no drawing: +-0.1 m",
    "vertical_dampers": "secondary vertical dampers (steel-wheel analogue 9.8 kN s/m, §7 row 9)",
    "lateral_dampers": "secondary lateral dampers (analogue 54.8 kN s/m, §7 row 8)",
    "damper_relief": "damper relief valves: blow-off forces x/÷ 1.5, post-blow-off slope 5-20 % of the damping",
    "bump_stops": "lateral bump stops: free play 20-40 mm, stiffness x/÷ 2",
    "traction_link": "rubber-bushed traction (centre pivot) link",
    "joint_rotation": "coupler rubber joints in rotation (the paper's coupler is moment-free, §7 row 1)",
    "joint_translation": "coupler rubber joints in translation (stiff, and the 1 ms step bounds them)",
    "draft_gear": "draft gear: bilinear with clearance (the form is the paper's, the values typical metro ones)",
    "coupler_bar": "coupler bar mass, inertia and geometry: +-30 % / +-0.1 m",
    "speed_controller": "the train's speed controller: our own gains (the real drive's are unknown), x/÷ 2",
}

_K2 = "estimate x/÷ 2"  # the shared reason of the stiffness and damping estimates without a better one
_M30 = "x0.7-1.3 (radii of gyration +-15 %)"
_H10 = "+-0.1 m about the estimate"

#: Every varied [E] parameter with its plausible range (low, high) and why; the first 18 are ``CORE``.
PARAMETERS: tuple[Parameter, ...] = (
    # -- the former screen (CORE), ranges unchanged --------------------------------------------------
    Parameter("car_body.head.inertia_aw0_kgm2[1,2]|car_body.middle.inertia_aw0_kgm2[1,2]", 0.8, 1.2,
              "pitch and yaw inertia of every car body x0.8-1.2 (radii of gyration +-10 %)", log=False, factor=True,
              group="body_inertia"),
    Parameter("car_body.head.inertia_aw0_kgm2[0]|car_body.middle.inertia_aw0_kgm2[0]", 0.7, 1.3,
              "roll inertia of every car body x0.7-1.3 (underfloor equipment)", log=False, factor=True,
              group="body_inertia"),
    Parameter("bogie.frame_mass_kg", 4000.0, 5600.0, "5.0-6.5 t bogies less the tyres", log=False, group="bogie_mass"),
    Parameter("tyres.running.radial_stiffness_Npm", 0.8e6, 2.0e6, "truck tyres 1006 mm at 40-60 kN, 0.9-1.1 MPa",
              group="running_tyre_vertical"),
    Parameter("tyres.running.radial_damping_Nspm", 1.5e3, 6.0e3, "rubber hysteresis 1.5-6 % of critical",
              group="running_tyre_vertical"),
    Parameter("tyres.running.cornering_stiffness_Nprad", 1.7e5, 2.9e5, "heavy-truck tyres at 50 kN",
              group="running_tyre_horizontal"),
    Parameter("tyres.guide.radial_stiffness_Npm", 0.6e6, 1.6e6, "guide tyres, smaller truck class",
              group="guide_tyres"),
    Parameter("tyres.guide.preload_N", 8.0e3, 2.5e4, "keeps both sides in contact under normal lateral loads",
              group="guide_tyres"),
    Parameter("tyres.stabilizing.radial_stiffness_Npm", 0.6e6, 1.6e6, "as the guide tyres", group="stabilizing_tyres"),
    Parameter("secondary_suspension.air_spring_stiffness_aw0_Npm[2]", 2.0e5, 4.0e5, "car-body bounce 1.0-1.5 Hz",
              group="air_spring_vertical"),
    Parameter("secondary_suspension.air_spring_stiffness_aw0_Npm[1]", 1.0e5, 3.0e5, "lateral shear of the bellows",
              group="air_spring_horizontal"),
    Parameter("secondary_suspension.vertical_damper_damping_Nspm", 0.6e4, 2.4e4, "8-30 % of critical in bounce",
              group="vertical_dampers"),
    Parameter("secondary_suspension.lateral_damper_damping_Nspm", 1.5e4, 6.0e4, "the semi-active range's middle",
              group="lateral_dampers"),
    Parameter("secondary_suspension.traction_link_stiffness_Npm", 2.0e6, 1.2e7, "rubber-bushed centre pivot link",
              group="traction_link"),
    Parameter("coupler.joint_rotational_stiffness_Nmprad", 1.0e3, 1.0e6,
              "rubber joints: soft in rotation (docs/fidelity.md; stiffer is outside the plausible range)",
              group="joint_rotation"),
    Parameter("coupler.joint_translational_stiffness_Npm", 5.0e6, 3.0e7,
              "rubber joint, stiff in translation (above ~3e7 the 150 kg bar needs a step under 1 ms)",
              group="joint_translation"),
    Parameter("coupler.first_slope_Npm", 1.0e6, 1.6e7, "draft gear before its knee", group="draft_gear"),
    Parameter("coupler.clearance_m", 0.0, 0.004, "0-4 mm free play (parameters §1.3: +-1.5 mm)", log=False,
              group="draft_gear"),
    # -- car bodies ----------------------------------------------------------------------------------
    Parameter("car_body.head.mass_aw0_kg|car_body.middle.mass_aw0_kg", 0.85, 1.05,
              "every body x0.85-1.05: Osaka/Kitakyushu cars weigh 25.4-28.1 t with bogies (§7 row 13), at or "
              "below ours", log=False, factor=True, group="body_mass"),
    Parameter("car_body.head.cg_height_aw0_m|car_body.middle.cg_height_aw0_m", 1.75, 2.05,
              "+-0.15 m: equipment in the skirts (lower) or on the roof (higher)", log=False, group="body_mass"),
    # -- bogies --------------------------------------------------------------------------------------
    Parameter("bogie.frame_inertia_kgm2[0,1,2]", 0.7, 1.3, _M30, log=False, factor=True, group="bogie_mass"),
    Parameter("bogie.cg_height_m", 0.25, 0.45, "+-0.1 m: motors and gearboxes low, the frame about the beam top",
              log=False, group="bogie_mass"),
    Parameter("bogie.running_tyre_half_track_m", 0.20, 0.30, "twin tyres 0.4-0.6 m apart on the 0.85 m beam top",
              log=False, group="bogie_geometry"),
    Parameter("bogie.guide_tyre_height_m", -0.40, -0.20, _H10 + " on the upper beam sides", log=False,
              group="bogie_geometry"),
    Parameter("bogie.stabilizing_tyre_height_m", -1.20, -1.00, _H10 + " on the lower beam sides (beam 1.5 m)",
              log=False, group="bogie_geometry"),
    # -- tyres ---------------------------------------------------------------------------------------
    Parameter("tyres.running.longitudinal_slip_stiffness_N", 0.5, 2.0, _K2, factor=True,
              group="running_tyre_horizontal"),
    Parameter("tyres.guide.radial_damping_Nspm", 0.5, 2.0, _K2 + " (rubber hysteresis)", factor=True,
              group="guide_tyres"),
    Parameter("tyres.guide.cornering_stiffness_Nprad", 0.5, 2.0, _K2, factor=True, group="guide_tyres"),
    Parameter("tyres.guide.longitudinal_slip_stiffness_N", 0.5, 2.0, _K2, factor=True, group="guide_tyres"),
    Parameter("tyres.stabilizing.radial_damping_Nspm", 0.5, 2.0, _K2 + " (rubber hysteresis)", factor=True,
              group="stabilizing_tyres"),
    Parameter("tyres.stabilizing.preload_N", 1.0e4, 3.0e4,
              "the guide tyres' range shifted up: 20 kN keeps contact on R100 (the vehicle file's note)", log=False,
              group="stabilizing_tyres"),
    Parameter("tyres.stabilizing.cornering_stiffness_Nprad", 0.5, 2.0, _K2, factor=True, group="stabilizing_tyres"),
    Parameter("tyres.stabilizing.longitudinal_slip_stiffness_N", 0.5, 2.0, _K2, factor=True,
              group="stabilizing_tyres"),
    *(Parameter(f"tyres.{kind}.{key}", 0.7, 1.3, "x0.7-1.3: tyre, wheel and rim build unknown", log=False,
                factor=True, group="tyre_inertia")
      for kind in ("running", "guide", "stabilizing") for key in ("mass_kg", "spin_inertia_kgm2")),
    *(Parameter(f"tyres.{kind}.friction_coefficient", 0.5, 0.8, "rubber on concrete, wet to dry", log=False,
                group="tyre_friction") for kind in ("running", "guide", "stabilizing")),
    *(Parameter(f"tyres.{kind}.rolling_resistance_coefficient", 0.007, 0.015, "truck tyres on concrete",
                log=False, group="tyre_friction") for kind in ("running", "guide", "stabilizing")),
    # -- secondary suspension -----------------------------------------------------------------------
    Parameter("secondary_suspension.air_spring_damping_Nspm[2]", 0.5, 2.0, _K2 + " (orifice and bellows losses)",
              factor=True, group="air_spring_vertical"),
    Parameter("secondary_suspension.air_spring_stiffness_aw0_Npm[0]", 1.0e5, 3.0e5,
              "longitudinal shear of the bellows, as the lateral", group="air_spring_horizontal"),
    Parameter("secondary_suspension.air_spring_damping_Nspm[0,1]", 0.5, 2.0, _K2 + " (bellows losses in shear)",
              factor=True, group="air_spring_horizontal"),
    Parameter("secondary_suspension.air_spring_half_spacing_m", 0.85, 1.05, _H10, log=False,
              group="secondary_geometry"),
    Parameter("secondary_suspension.air_spring_height_m", 0.9, 1.1, _H10, log=False, group="secondary_geometry"),
    Parameter("secondary_suspension.vertical_damper_half_spacing_m", 0.95, 1.15, _H10, log=False,
              group="secondary_geometry"),
    Parameter("secondary_suspension.vertical_damper_height_m", 0.9, 1.1, _H10, log=False, group="secondary_geometry"),
    Parameter("secondary_suspension.lateral_damper_height_m", 0.8, 1.0, _H10, log=False, group="secondary_geometry"),
    Parameter("secondary_suspension.bump_stop_height_m", 0.9, 1.1, _H10, log=False, group="secondary_geometry"),
    Parameter("secondary_suspension.traction_link_height_m", 0.5, 0.7, _H10, log=False, group="secondary_geometry"),
    Parameter("secondary_suspension.vertical_damper_blowoff_force_N", 1 / 1.5, 1.5, "x/÷ 1.5", factor=True,
              group="damper_relief"),
    Parameter("secondary_suspension.lateral_damper_blowoff_force_N", 1 / 1.5, 1.5, "x/÷ 1.5 (F_max about 10 kN)",
              factor=True, group="damper_relief"),
    Parameter("secondary_suspension.damper_post_blowoff_ratio", 0.05, 0.2, "5-20 % of the damping",
              group="damper_relief"),
    Parameter("secondary_suspension.bump_stop_gap_m", 0.02, 0.04, "20-40 mm free play", log=False,
              group="bump_stops"),
    Parameter("secondary_suspension.bump_stop_stiffness_Npm", 0.5, 2.0, _K2, factor=True, group="bump_stops"),
    Parameter("secondary_suspension.traction_link_damping_Nspm", 0.5, 2.0, _K2, factor=True, group="traction_link"),
    # -- coupler -------------------------------------------------------------------------------------
    Parameter("coupler.joint_rotational_damping_Nmsprad", 0.5, 2.0, _K2, factor=True, group="joint_rotation"),
    Parameter("coupler.joint_translational_damping_Nspm", 0.5, 1.0,
              "x0.5-1: more damping on the 150 kg bar with the stiffest joints (3e7 N/m) diverges at the 1 ms step",
              factor=True, group="joint_translation"),
    Parameter("coupler.knee_deflection_m", 0.01, 0.03, "10-30 mm of stroke before the second slope", log=False,
              group="draft_gear"),
    Parameter("coupler.second_slope_Npm", 0.5, 2.0, _K2, factor=True, group="draft_gear"),
    Parameter("coupler.draft_gear_damping_Nspm", 0.5, 2.0, _K2, factor=True, group="draft_gear"),
    Parameter("coupler.bar_mass_kg", 1.0, 1.3,
              "x1.0-1.3: a lighter bar on the stiffest joints (3e7 N/m) would need a step under 1 ms", log=False,
              factor=True, group="coupler_bar"),
    Parameter("coupler.bar_inertia_kgm2[0,1,2]", 0.7, 1.3, "x0.7-1.3", log=False, factor=True, group="coupler_bar"),
    Parameter("coupler.pivot_inset_m", 0.4, 0.6, _H10 + " (bar 0.8-1.2 m)", log=False, group="coupler_bar"),
    Parameter("coupler.height_m", 0.95, 1.15, _H10 + " about the underframe level", log=False, group="coupler_bar"),
    # -- traction ------------------------------------------------------------------------------------
    Parameter("traction.speed_gain_Nspm", 0.5, 2.0, "x/÷ 2", factor=True, group="speed_controller"),
    Parameter("traction.integral_gain_Npm", 0.5, 2.0, "x/÷ 2", factor=True, group="speed_controller"),
    Parameter("traction.max_tractive_force_per_car_N", 0.8, 1.2, "x0.8-1.2 (about 0.15 g at AW3)", log=False,
              factor=True, group="speed_controller"),
)
#: The former (18-parameter, ungrouped) screen: ``monorail sensitivity --screen core``.
CORE = tuple(p.path for p in PARAMETERS[:18])

_AW0 = "places the passengers only: the study runs AW0 (the paper's straight comparison), which has none"
_MR = ("the semi-active MR damper model: used only when a controller puts a damper in MR mode; the claim runs are "
       "passive")
_ICD = ("the inter-car damper is absent by decision (no source, docs/parameters.md §1.3); its geometry and relief "
        "act only with a damper; the damper itself is scanned in docs/fidelity.md §2.1")
_FLEX = ("the flexible car body is off in the default vehicle (rigid bodies, as the paper's ADAMS model); its "
         "frequencies and damping act only with it on and are scanned in docs/fidelity.md §7")
#: The [E] values the screen leaves out, and why each cannot be varied meaningfully here.
_ACTIVE = ("the fully active mode's actuator (action_mode 'active' only, issue 29 §2); the screen's runs are passive "
           "and semi-active, which never read it")
EXCLUDED: dict[str, str] = {
    **{f"actuator.{d}.{k}": _ACTIVE for d in ("lateral", "vertical")
       for k in ("force_limit_N", "stroke_limit_m", "bandwidth_Hz", "efficiency", "parallel_to_passive_damper")},
    "car_body.head.seats": "an integer count; " + _AW0,
    "car_body.middle.seats": "an integer count; " + _AW0,
    "car_body.head.floor_length_m": _AW0,
    "car_body.middle.floor_length_m": _AW0,
    "car_body.floor_width_m": _AW0,
    "car_body.passenger_cg_above_floor_m": _AW0,
    "car_body.accelerometer_inboard_m": "moves the floor points above the bogies only; every claim statistic reads "
                                        "the centre floor point",
    "coupler.joint_rotation_update": "numerical: how the bars' joint rotation is stepped; the screen's joint range "
                                     "ends at 1e6 N m/rad, where the explicit step is stable and the more accurate "
                                     "one (docs/fidelity.md §2.2)",
    "tyres.slip_speed_floor_mps": "numerical: acts below 5 m/s of rolling speed only; every run is at 10 m/s "
                                  "(36 km/h) or 22 m/s (80 km/h)",
    "secondary_suspension.air_spring_load_levelling": "a switch; at AW0 the carried load is the tare, so levelling "
                                                      "changes no stiffness",
    **{f"inter_car_damper.{k}": _ICD for k in ("damping_Nspm", "lateral_damping_Nspm", "half_spacing_m", "height_m",
                                               "blowoff_force_N", "post_blowoff_ratio")},
    **{f"car_body.flexible.{k}": _FLEX for k in ("enabled", "vertical_bending_hz", "vertical_bending_damping_ratio",
                                                  "torsion_hz", "torsion_damping_ratio", "lateral_bending_hz",
                                                  "lateral_bending_damping_ratio", "joint_hz", "joint_damping_ratio")},
    **{f"mr_damper.{slot}.{k}": _MR for slot in ("lateral", "vertical")
       for k in ("viscous_off_Nspm", "viscous_on_Nspm", "yield_force_off_N", "yield_force_max_N", "current_scale_A",
                 "max_current_A", "smoothing_velocity_mps", "lag_time_constant_s")},
}
