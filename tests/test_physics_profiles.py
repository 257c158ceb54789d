"""The physics profiles against their reference figures (shared/DESIGN.md), measured with
the benchmark's own probe (`envs.physics_probe`), and their randomisation."""

from dataclasses import replace

import mujoco
import numpy as np
import pytest

from envs import constants as C
from envs import physics_probe as probe
from envs.parallel_env import AirHockeyParallelEnv, EnvConfig
from envs.physics import (PROFILES, PhysicsParams, PhysicsProfile, RandomizeConfig, dampratio_of_restitution,
                          randomized, restitution_of_dampratio)
from envs.sim import AirHockeySim

TARGETS = {
    PhysicsProfile.CHALLENGE: {"rim_normal_restitution": 0.72, "rim_tangential_ratio": 0.82,
                               "mallet_out_in_ratio": 1.49, "decay_x_per_s": 0.50, "decay_y_per_s": 0.50},
    PhysicsProfile.REAL_TABLE: {"rim_normal_restitution": 0.79, "rim_tangential_ratio": 0.84,
                                "decay_x_per_s": 0.2125, "decay_y_per_s": 0.2562},
}


@pytest.fixture(scope="module", params=list(PhysicsProfile), ids=lambda p: p.value)
def report(request):
    sim = AirHockeySim(physics=PROFILES[request.param])
    yield request.param, probe.measure(sim)
    sim.close()


def test_every_figure_is_within_5_percent_of_the_profiles_reference(report):
    profile, measured = report
    summary = measured.summary()
    for key, target in TARGETS[profile].items():
        assert summary[key] == pytest.approx(target, rel=0.05), (key, summary[key], target)


def test_no_rim_bounce_gains_energy(report):
    _, measured = report
    for bounce in measured.rim:
        tangential = 0.0 if np.isnan(bounce.tangential_ratio) else bounce.tangential_ratio
        # Speed after / before, from the two ratios and the incidence.
        angle = np.radians(bounce.incidence_deg)
        kept = np.hypot(bounce.normal_restitution * np.sin(angle), tangential * np.cos(angle))
        assert 0.5 < kept < 1.0, bounce


def test_strikes_are_faster_than_the_mallet_and_head_on_bounces_do_not_spin(report):
    _, measured = report
    for strike in measured.strikes:
        assert strike.mallet_speed_m_s == pytest.approx(strike.commanded_m_s, rel=0.05)  # the joint servo follows
        assert 1.3 < strike.out_in_ratio < 1.7, strike
    for bounce in measured.rim:
        if bounce.incidence_deg == 90.0:
            assert abs(bounce.spin_after_rad_s) < 1e-6
        else:  # an oblique bounce off a gripping rim spins the puck
            assert abs(bounce.spin_after_rad_s) > 1.0


@pytest.mark.parametrize("profile", list(PhysicsProfile), ids=lambda p: p.value)
def test_a_straight_shot_loses_the_decay_rate_in_m_s_per_metre_it_travels(profile):
    """dv/dt = -c v means dv/dx = -c: hand-computed arrival speeds at the opponent's goal, or
    the rest point v0 / c beyond the start where that is short of it."""
    c = TARGETS[profile]["decay_x_per_s"]
    g = C.GEOMETRY
    arrival_x_robot = g.opponent_end_x_robot - g.puck_radius  # 2.45235
    sim = AirHockeySim(physics=PROFILES[profile])
    try:
        for start, speed in ((1.06, 1.5), (1.31, 0.95), (0.81, 0.6)):
            shot = probe.shot_reach(sim, start, speed)
            expected = speed - c * (arrival_x_robot - start)
            if expected > 0.02:
                assert shot.stop_x_robot is None
                assert shot.arrival_speed_m_s == pytest.approx(expected, abs=0.03), shot
            else:
                assert shot.arrival_speed_m_s is None
                assert shot.stop_x_robot == pytest.approx(start + speed / c, abs=0.03), shot
        for start, speed in ((1.06, 0.0), (1.06, float("nan")), (1.6, 1.0), (0.5, 1.0)):
            with pytest.raises(ValueError, match="shot"):
                probe.shot_reach(sim, start, speed)
    finally:
        sim.close()


def test_the_scene_files_hold_the_default_profile():
    """The MJCF's own contact values are the `challenge` profile's, so the model opened in a
    viewer plays like the env."""
    from envs.scene import build_scene_model
    model = build_scene_model()
    params = PROFILES[PhysicsProfile.CHALLENGE]
    rim, mallet = model.geom(C.RIM_GEOMS[0]).id, model.geom(C.mallet_geom("home")).id
    np.testing.assert_allclose(model.geom_solref[rim], (params.rim_timeconst_s, params.rim_dampratio))
    np.testing.assert_allclose(model.geom_solimp[rim], params.rim_solimp)
    assert model.geom_friction[rim, 0] == params.rim_friction
    np.testing.assert_allclose(model.geom_solref[mallet], (params.mallet_timeconst_s, params.mallet_dampratio))
    puck_x = model.jnt_dofadr[model.joint("puck_x").id]
    assert model.dof_damping[puck_x] == params.puck_damping_x
    assert model.body_mass[model.body(C.PUCK_BODY).id] == params.puck_mass_kg


def test_restitution_and_damping_ratio_are_inverse():
    for e in (0.5, 0.72, 0.79, 0.95):
        assert restitution_of_dampratio(dampratio_of_restitution(e)) == pytest.approx(e, rel=1e-12)
    # Hand-computed: z = 0.1 gives exp(-0.1 pi / sqrt(0.99)) = 0.7292.
    assert restitution_of_dampratio(0.1) == pytest.approx(0.72925, abs=1e-5)


def test_randomized_params_are_within_their_ranges_and_deterministic():
    base, config = PROFILES[PhysicsProfile.CHALLENGE], RandomizeConfig()
    draws = [randomized(base, config, np.random.default_rng(s)) for s in range(50)]
    again = [randomized(base, config, np.random.default_rng(s)) for s in range(50)]
    assert draws == again
    e0 = restitution_of_dampratio(base.rim_dampratio)
    for p in draws:
        assert config.rim_restitution[0] - 1e-9 <= restitution_of_dampratio(p.rim_dampratio) / e0 <= config.rim_restitution[1] + 1e-9
        assert config.rim_friction[0] <= p.rim_friction / base.rim_friction <= config.rim_friction[1]
        assert config.puck_mass[0] <= p.puck_mass_kg / base.puck_mass_kg <= config.puck_mass[1]
        assert config.puck_damping[0] <= p.puck_damping_x / base.puck_damping_x <= config.puck_damping[1]
    assert len({p.puck_mass_kg for p in draws}) == 50


def test_env_randomises_per_episode_seeded_and_reports_it_at_reset():
    config = EnvConfig(randomize=RandomizeConfig())
    env, twin = AirHockeyParallelEnv(config), AirHockeyParallelEnv(config)
    _, infos = env.reset(seed=3)
    _, infos_twin = twin.reset(seed=3)
    assert infos["home"]["physics"] == infos_twin["home"]["physics"] == infos["away"]["physics"]
    first = infos["home"]["physics"]
    _, infos = env.reset()
    assert infos["home"]["physics"] != first  # a new draw each episode
    # What is reported is what the model runs.
    m = env.sim.model
    assert m.body_mass[m.body(C.PUCK_BODY).id] == infos["home"]["physics"]["puck_mass_kg"]
    # The serves do not depend on whether randomisation is on.
    plain = AirHockeyParallelEnv(EnvConfig())
    obs_plain, _ = plain.reset(seed=3)
    obs_random, _ = twin.reset(seed=3)
    np.testing.assert_array_equal(obs_plain["home"], obs_random["home"])
    for e in (env, twin, plain):
        e.close()


def test_a_heavier_puck_decays_slower_as_damping_over_mass_says():
    params = replace(PROFILES[PhysicsProfile.CHALLENGE], puck_mass_kg=0.02)
    sim = AirHockeySim(physics=params)
    assert probe.free_flight_decay(sim, 0) == pytest.approx(0.25, rel=0.01)
    sim.close()


def test_bad_physics_params_are_refused():
    with pytest.raises(ValueError, match="rim_dampratio"):
        replace(PROFILES[PhysicsProfile.CHALLENGE], rim_dampratio=1.5)
    with pytest.raises(ValueError, match="puck_mass"):
        RandomizeConfig(puck_mass=(1.1, 0.9))
    with pytest.raises(ValueError, match="physics"):
        EnvConfig(physics="challenge")


def test_a_strike_beyond_joint_1s_speed_limit_is_refused(sim):
    with pytest.raises(ValueError, match="over its limit"):
        probe.mallet_strike(sim, 2.0)
