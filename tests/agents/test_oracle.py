"""The LQR oracle: its Riccati solver against SciPy's, its state coordinates, and what it does."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import scipy.linalg

import monorail_env  # noqa: F401
from monorail_env.agents import fixed, oracle


def _random_system(rng: np.random.Generator, n: int = 12, m: int = 3):
    A = rng.normal(size=(n, n))
    A *= 1.05 / np.max(np.abs(np.linalg.eigvals(A)))  # slightly unstable: the feedback must stabilise
    B = rng.normal(size=(n, m))
    C = rng.normal(size=(n + m, n))
    D = rng.normal(size=(n + m, m))
    return A, B, C.T @ C, D.T @ D + 0.1 * np.eye(m), C.T @ D


def test_doubling_solver_matches_scipy_qz_with_cross_term():
    """Two methods for the same Riccati equation (SciPy: QZ on the symplectic pencil)."""
    rng = np.random.default_rng(3)
    for _ in range(3):
        A, B, Q, R, N = _random_system(rng)
        ours = oracle.solve_dare(A, B, Q, R, N)
        ref = scipy.linalg.solve_discrete_are(A, B, Q, R, s=N)
        np.testing.assert_allclose(ours, ref, rtol=1e-8, atol=1e-8 * np.abs(ref).max())


def test_doubling_solver_refuses_an_unstabilisable_system():
    A = np.diag([1.2, 0.5])  # the unstable mode has no input
    B = np.array([[0.0], [1.0]])
    with pytest.raises(RuntimeError, match="stabilisable"):
        oracle.solve_dare(A, B, np.eye(2), np.eye(1), np.zeros((2, 1)))


@pytest.fixture(scope="module")
def single_car():
    env = gym.make("monorail_env:MonorailSingleCar-v1", comfort_baseline="none", track_class="B",
                   episode_duration=4.0, max_episode_steps=-1)
    design = oracle.design_lqr(env)
    yield env, design
    env.close()


def test_design_is_stabilising_and_splits_only_the_unit_circle(single_car):
    env, design = single_car
    sim = env.unwrapped.simulator
    n_spin = len(sim.tables.tyre_names)
    assert design.closed_loop_spectral_radius < 1.0
    # the split holds at least the common position along the beam (and the spin angles of hinged tyres)
    assert design.split_modes >= 1 + (0 if sim.spin_in_kernel else n_spin)
    assert design.kept_modes + design.split_modes == 2 * sim.model.nv + (n_spin if sim.spin_in_kernel else 0)
    assert np.all(np.isfinite(design.gain)) and np.abs(design.gain).max() > 0


def test_state_deviation_is_zero_on_the_smooth_running_state_and_sees_an_offset(single_car):
    """The train's advance along the beam and the tyres' spin angles are not deviations; a lateral
    offset of the car body is, in the right coordinate."""
    env, design = single_car
    sim = env.unwrapped.simulator
    policy = oracle.LQROracle(env, design=design)
    sim.reset(profiles=np.zeros_like(sim.profiles))
    sim.step(500)  # 0.5 s further along the smooth beam: 11 m at 80 km/h, tyres turned ~22 rad
    dx = policy.state_deviation().copy()
    nv = sim.model.nv
    assert np.abs(dx[:nv]).max() < 1e-5  # m or rad: positions and angles
    # velocities: only the speed controller's slow drift of the common speed (~1 mm/s) and the
    # tyres' spin with it, both in the block the design splits off, so the action does not see them
    body, dof = sim.tables.car_i[0]
    assert abs(dx[nv + dof]) < 5e-3
    idle = np.abs(design.gain @ dx).max()
    adr = sim.model.jnt_qposadr[sim.model.body_jntadr[body]]
    sim.data.qpos[adr + 1] += 1e-3
    offset = policy.state_deviation()
    assert offset[dof + 1] == pytest.approx(1e-3, abs=2e-5)
    assert idle < 0.05 * np.abs(design.gain @ offset).max()


def test_heavy_action_weight_gives_passive(single_car):
    """As the action's weight grows the optimal offset vanishes: the oracle rides as passive."""
    env, _ = single_car
    design = oracle.design_lqr(env, control_weight=1e6)
    assert np.abs(design.gain).max() < 1e-3 * np.abs(oracle.design_lqr(env).gain).max()


def _ride(env, policy, seed):
    return fixed.ride_episode(env, policy, seed)["episode_summary"]


def test_oracle_rides_better_than_passive_on_an_unseen_beam():
    """The design knows nothing of this beam; an optimal feedback of the exact state must still ride
    better than the passive dampers it sits on, laterally and vertically."""
    kw = dict(comfort_baseline="none", track_class="B", episode_duration=4.0, max_episode_steps=-1)
    passive = gym.make("monorail_env:MonorailSingleCar-v1", action_mode="passive", **kw)
    active = gym.make("monorail_env:MonorailSingleCar-v1", **fixed.env_kwargs_for(fixed.ORACLE), **kw)
    base = _ride(passive, None, seed=7)
    ride = _ride(active, fixed.make_policy(fixed.ORACLE, active), seed=7)
    assert np.mean(ride["sperling_lateral"]) < 0.97 * np.mean(base["sperling_lateral"])
    assert np.mean(ride["sperling_vertical"]) < np.mean(base["sperling_vertical"])
    passive.close()
    active.close()


def test_bad_inputs_are_refused(single_car):
    env, _ = single_car
    with pytest.raises(ValueError, match="control_weight"):
        oracle.design_lqr(env, control_weight=0.0)
    with pytest.raises(ValueError, match="cost"):
        oracle.design_lqr(env, cost="comfort")
    force_env = gym.make("monorail_env:MonorailSingleCar-v1", action_mode="force", comfort_baseline="none")
    with pytest.raises(ValueError, match="passive_offset"):
        oracle.design_lqr(force_env)
    curve = gym.make("monorail_env:MonorailCurve-v1", comfort_baseline="none")
    with pytest.raises(ValueError, match="straight"):
        oracle.design_lqr(curve)
