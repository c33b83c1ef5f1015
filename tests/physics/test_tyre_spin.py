"""The two tyre-spin formulations (``scenario.tyre_spin``): the kernel's spin states against MuJoCo's
hinged tyre bodies, the slip law's closed form, and stability without a speed floor."""

from __future__ import annotations

import mujoco
import numpy as np
import pandas as pd
import pytest

from monorail_env.analysis.linear import linearize, modes
from monorail_env.config import load_scenario, load_vehicle
from monorail_env.metrics.sperling import sperling_from_weighted_rms
from monorail_env.physics import kernel as K
from monorail_env.physics.simulator import TrainSimulator
from monorail_env.vehicle.layout import RUNNING

RIDE = {"irregularity": {"psd": "iso8608", "track_class": "B"}, "seed": 3, "speed_kmh": 80.0}


def _sim(tyre_spin: str, vehicle_overrides=None, **overrides) -> TrainSimulator:
    sc = load_scenario(overrides={**RIDE, **overrides, "tyre_spin": tyre_spin})
    return TrainSimulator(sc, load_vehicle(overrides=vehicle_overrides))


def _rms(df: pd.DataFrame, pattern: str) -> pd.Series:
    cols = [c for c in df.columns if pattern in c]
    assert cols, pattern
    return np.sqrt((df[cols] ** 2).mean())


@pytest.fixture(scope="module")
def rides():
    """The same 4-car train on the same class-B beam, 3 s, in each formulation."""
    out = {}
    for f in ("mujoco", "kernel"):
        sim = _sim(f)
        df = sim.run(3.0, record_rate_hz=500, progress=False)
        ms = sim.take_weighted_acceleration_mean_square()  # (cars, points, [vertical, lateral])
        out[f] = (sim, df, ms)
    return out


def test_the_kernel_formulation_has_the_same_dof_on_the_16_body_skeleton(rides):
    hinge, kernel = rides["mujoco"][0], rides["kernel"][0]
    assert hinge.dof == kernel.dof == 4 * 38 + 3 * 6
    assert kernel.model.nbody == hinge.model.nbody - len(hinge.tables.tyre_names)
    assert kernel.model.nv == hinge.model.nv - len(hinge.tables.tyre_names)


def test_mass_and_centres_of_mass_are_the_same(rides):
    """The bogie carries its tyres' mass: the same total, and each bogie's centre of mass where the
    hinged bogie's subtree has it (an independent sum over MuJoCo's own bodies)."""
    hinge, kernel = rides["mujoco"][0], rides["kernel"][0]
    assert kernel.model.body_mass.sum() == pytest.approx(hinge.model.body_mass.sum(), rel=1e-12)
    for sim in (hinge, kernel):
        mujoco.mj_forward(sim.model, sim.data)
    for name in hinge.tables.bogie_names:
        bh = mujoco.mj_name2id(hinge.model, mujoco.mjtObj.mjOBJ_BODY, name)
        bk = mujoco.mj_name2id(kernel.model, mujoco.mjtObj.mjOBJ_BODY, name)
        assert kernel.model.body_subtreemass[bk] == pytest.approx(hinge.model.body_subtreemass[bh], rel=1e-12)
        np.testing.assert_allclose(kernel.data.subtree_com[bk], hinge.data.subtree_com[bh], atol=1e-4)


def test_ride_comfort_and_tyre_forces_agree(rides):
    """Floor accelerations and Sperling within 1 %, tyre forces within 2 % (RMS over the ride)."""
    (_, dh, msh), (_, dk, msk) = rides["mujoco"], rides["kernel"]
    for pattern in ("acc_lateral", "acc_vertical"):
        rel = (_rms(dk, pattern) / _rms(dh, pattern) - 1).abs()
        assert rel.max() < 0.01, (pattern, rel.idxmax(), rel.max())
    wh = np.vectorize(sperling_from_weighted_rms)(np.sqrt(msh))
    wk = np.vectorize(sperling_from_weighted_rms)(np.sqrt(msk))
    np.testing.assert_allclose(wk, wh, rtol=0.01)
    for pattern in ("radial_N", "side_N", "long_N"):
        rel = (_rms(dk, pattern) / _rms(dh, pattern) - 1).abs()
        assert rel.max() < 0.02, (pattern, rel.idxmax(), rel.max())


def test_longitudinal_dynamics_agree(rides):
    """Speed holding, the traction force and the coupler forces within 2 % (RMS over the ride)."""
    (_, dh, _), (_, dk, _) = rides["mujoco"], rides["kernel"]
    for pattern in ("speed_mps", "traction_force", "coupler0_force", "coupler1_force", "coupler2_force"):
        rel = (_rms(dk, pattern) / _rms(dh, pattern) - 1).abs()
        assert rel.max() < 0.02, (pattern, rel.max())


def test_a_traction_transient_agrees():
    """The set speed raised by 5 km/h: the train accelerates the same way in both formulations."""
    out = {}
    for f in ("mujoco", "kernel"):
        sim = _sim(f, n_cars=2)
        sim.gp[K.GP_VREF] = 85.0 / 3.6
        out[f] = sim.run(3.0, record_rate_hz=100, progress=False)
    a, b = out["mujoco"], out["kernel"]
    gained = a["car0_speed_mps"].iloc[-1] - a["car0_speed_mps"].iloc[0]
    assert gained > 0.3  # it did accelerate
    for col in ("car0_speed_mps", "car1_speed_mps", "traction_force_per_car_N", "coupler0_force_N"):
        err = np.sqrt(((b[col] - a[col]) ** 2).mean()) / np.sqrt((a[col] ** 2).mean())
        assert err < 0.02, (col, err)


def test_free_decay_modes_agree():
    """The single car's car-body and bogie modes from both linearisations within 1 %."""
    found = {}
    for f in ("mujoco", "kernel"):
        sim = _sim(f, n_cars=1, irregularity={"psd": "none"})
        table = modes(linearize(sim), f_min_hz=0.3, f_max_hz=20.0)
        found[f] = table[table.kind.isin(["car body", "bogie"])].set_index("name")
    h, k = found["mujoco"], found["kernel"]
    common = [n for n in h.index.unique() if n in k.index and (h.index == n).sum() == 1 and (k.index == n).sum() == 1]
    assert len(common) >= 5
    for name in common:
        assert k.loc[name, "frequency_hz"] == pytest.approx(h.loc[name, "frequency_hz"], rel=0.01), name
        assert k.loc[name, "damping_ratio"] == pytest.approx(h.loc[name, "damping_ratio"], rel=0.01, abs=0.002), name


def test_the_spin_sits_at_the_slip_laws_equilibrium():
    """Steady running on a smooth beam: each running tyre turns at v (1 + kappa) / r_roll with
    kappa = F_long / C_kappa (the slip law, solved by hand), whatever the formulation."""
    for f in ("mujoco", "kernel"):
        sim = _sim(f, n_cars=1, irregularity={"psd": "none"})
        sim.step(500)
        t = sim.tables
        run = np.flatnonzero(t.tyre_i[:, K.TI_KIND] == RUNNING)
        out = sim.outputs["tyre_out"][run]
        v = float(sim.outputs["car_out"][0, K.CO_V])
        kappa = out[:, K.TO_LONG] / t.tyre_f[run, K.TF_CKAPPA]
        expected = v * (1 + kappa) / t.tyre_f[run, K.TF_ROLL_RADIUS]
        np.testing.assert_allclose(out[:, K.TO_SPIN], expected, rtol=2e-4, err_msg=f)
        assert np.abs(kappa).max() > 1e-5  # rolling resistance and traction do make a slip


def _longitudinal_forces(sim: TrainSimulator, steps: int) -> np.ndarray:
    out = []
    for _ in range(steps):
        sim.step(1)
        out.append(sim.outputs["tyre_out"][:, K.TO_LONG].copy())
    return np.array(out)


def test_the_kernel_spin_is_stable_where_the_hinge_needs_the_speed_floor():
    """With the slip speed floor taken away (0.01 m/s) at 5 km/h, the spin-slip coupling is stiffer
    than the 1 ms step: MuJoCo's explicit hinge chatters (the tyre forces flip sign every step, up to
    the friction limit), the kernel's update rolls as smoothly as with the floor."""
    low = {"speed_kmh": 5.0, "n_cars": 1, "irregularity": {"psd": "none"}}
    smooth = _longitudinal_forces(_sim("kernel", **low), 500)  # the default floor, 5 m/s
    kernel = _longitudinal_forces(_sim("kernel", {"tyres": {"slip_speed_floor_mps": 0.01}}, **low), 500)
    hinge = _longitudinal_forces(_sim("mujoco", {"tyres": {"slip_speed_floor_mps": 0.01}}, **low), 500)
    np.testing.assert_allclose(np.abs(kernel).mean(), np.abs(smooth).mean(), rtol=0.01)
    assert np.abs(np.diff(kernel, axis=0)).max() < 1.0  # N per step: no chatter
    assert np.abs(hinge).mean() > 10 * np.abs(kernel).mean()  # the hinge chatters
