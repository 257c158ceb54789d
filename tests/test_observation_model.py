"""The observation model: motion-capture noise on the puck pose with the configured variances,
velocities as finite differences of the noisy poses, whole-step delays, per side and seeded."""

import numpy as np
import pytest

from agents import HoldAgent
from envs import AirHockeyParallelEnv, EnvConfig
from envs import constants as C
from envs.observation import PuckNoise, PuckObserver

HOLD = {side: HoldAgent().act(None) for side in C.ROBOTS}


def _run(config: EnvConfig, steps: int, seed: int = 4, puck=((-0.4, 0.1), (0.6, 0.3))):
    """Observations of both sides and the true ones, for a puck sliding free of the arms."""
    env, truth = AirHockeyParallelEnv(config), AirHockeyParallelEnv(EnvConfig())
    seen, true = [], []
    for e in (env, truth):
        e.reset(seed=seed)
        e.sim.set_puck(np.array(puck[0]), np.array(puck[1]))
    seen.append(env._observations(reset=True))
    true.append(truth._observations())
    for _ in range(steps):
        seen.append(env.step(HOLD)[0])
        true.append(truth.step(HOLD)[0])
    return ([np.stack([o[s] for o in seen]) for s in C.ROBOTS], [np.stack([o[s] for o in true]) for s in C.ROBOTS])


def test_noise_statistics_match_the_configured_variances():
    noise = PuckNoise()
    observer = PuckObserver(noise, 0, np.random.default_rng(0))
    puck = np.array([0.8, -0.1, 0.3, 0.0, 0.0, 0.0])
    samples = np.array([observer.reset(puck)] + [observer.step(puck) for _ in range(20000)])
    errors = samples[:, 0:3] - puck[0:3]
    np.testing.assert_allclose(errors.var(axis=0), [noise.x_var_m2, noise.y_var_m2, noise.yaw_var_rad2], rtol=0.05)
    assert (np.abs(errors.mean(axis=0)) < 4 * np.sqrt(errors.var(axis=0) / len(errors))).all()  # unbiased
    # Finite differences of two independent noisy poses: twice the variance, over dt^2.
    rates = samples[:, 3:6]
    np.testing.assert_allclose(rates.var(axis=0), 2 * np.array([noise.x_var_m2, noise.y_var_m2, noise.yaw_var_rad2])
                               / C.CONTROL_DT_S**2, rtol=0.05)


def test_observed_velocity_is_the_finite_difference_of_observed_positions():
    config = EnvConfig(obs_noise=PuckNoise())
    seen, true = _run(config, 30)
    for side in range(2):
        pos = seen[side][:, 0:2].astype(float)
        np.testing.assert_allclose(seen[side][1:, 3:5], (pos[1:] - pos[:-1]) / C.CONTROL_DT_S, atol=2e-3)
        # ... and noisy: not the true state, but near it.
        assert not np.array_equal(seen[side][:, 0:6], true[side][:, 0:6])
        assert np.abs(seen[side][:, 0:2] - true[side][:, 0:2]).max() < 0.005
    # The joints are never touched.
    np.testing.assert_array_equal(seen[0][:, 6:], true[0][:, 6:])


@pytest.mark.parametrize("delay", [1, 3])
def test_delay_shifts_the_puck_part_by_exactly_k_steps(delay):
    seen, true = _run(EnvConfig(obs_delay_steps=delay), 20)
    for side in range(2):
        np.testing.assert_array_equal(seen[side][delay:, 0:6], true[side][:-delay, 0:6])
        np.testing.assert_array_equal(seen[side][:delay, 0:6], np.repeat(true[side][:1, 0:6], delay, axis=0))
        np.testing.assert_array_equal(seen[side][:, 6:], true[side][:, 6:])


def test_noise_and_delay_apply_per_side_and_are_seeded():
    config = EnvConfig(obs_noise=PuckNoise(), obs_delay_steps=2, obs_sides=("away",))
    seen, true = _run(config, 15)
    np.testing.assert_array_equal(seen[0], true[0])  # home sees the true puck
    assert not np.array_equal(seen[1][:, 0:6], true[1][:, 0:6])
    again, _ = _run(config, 15)
    np.testing.assert_array_equal(seen[1], again[1])
    other_seed, _ = _run(config, 15, seed=5)
    assert not np.array_equal(seen[1][:, 0:2], other_seed[1][:, 0:2])
    # Two noisy sides draw their own noise.
    both, both_true = _run(EnvConfig(obs_noise=PuckNoise()), 5)
    error_home, error_away = (both[s][:, 0:2] - both_true[s][:, 0:2] for s in range(2))
    assert np.corrcoef(error_home.ravel(), error_away.ravel())[0, 1] ** 2 < 0.5
    assert not np.allclose(np.abs(error_home), np.abs(error_away))


def test_bad_observation_settings_are_refused():
    with pytest.raises(ValueError, match="obs_delay_steps"):
        EnvConfig(obs_delay_steps=-1)
    with pytest.raises(ValueError, match="obs_sides"):
        EnvConfig(obs_sides=("left",))
    with pytest.raises(ValueError, match="x_var_m2"):
        PuckNoise(x_var_m2=-1.0)
