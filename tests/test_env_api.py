"""PettingZoo conformance, determinism, reward terms, mirroring, bad input, rendering."""

import numpy as np
import pytest
from pettingzoo.test import api_test, parallel_api_test
from pettingzoo.utils import parallel_to_aec

from agents import HoldAgent, RandomWalkAgent
from envs import REWARD_TERMS, AirHockeyParallelEnv, EnvConfig, RewardConfig, ServeConfig, ServeMode
from envs import constants as C
from envs import obs_layout as L
from envs.rendering import rendering_available


@pytest.mark.parametrize("opponent_ee", [False, True])
def test_pettingzoo_parallel_and_aec_api(opponent_ee):
    config = EnvConfig(opponent_ee_in_obs=opponent_ee)
    parallel_api_test(AirHockeyParallelEnv(config), num_cycles=400)
    # Only the AEC test checks that observations lie in their space and dtype.
    api_test(parallel_to_aec(AirHockeyParallelEnv(config)), num_cycles=400)


def _play(env, seed, steps, agents):
    """Observations of both sides over `steps` steps, resetting (unseeded) after each episode."""
    observations, _ = env.reset(seed=seed)
    for i, agent in enumerate(agents.values()):
        agent.reset(seed=seed + i)
    trace, resets = [], 0
    for _ in range(steps):
        actions = {side: agents[side].act(observations[side]) for side in env.agents}
        observations, _, terminations, truncations, _ = env.step(actions)
        trace.append(np.concatenate([observations["home"], observations["away"]]))
        if any(terminations.values()) or any(truncations.values()):
            observations, _ = env.reset()
            resets += 1
    return np.array(trace), resets


def test_same_seed_gives_bit_identical_matches_over_resets():
    config = EnvConfig(horizon=200)
    env = AirHockeyParallelEnv(config)
    first, resets = _play(env, 11, 600, {"home": RandomWalkAgent(), "away": RandomWalkAgent()})
    second, _ = _play(env, 11, 600, {"home": RandomWalkAgent(), "away": RandomWalkAgent()})
    third, _ = _play(AirHockeyParallelEnv(config), 11, 600, {"home": RandomWalkAgent(), "away": RandomWalkAgent()})
    assert resets >= 2
    np.testing.assert_array_equal(first, second)
    np.testing.assert_array_equal(first, third)


def test_different_seeds_give_different_serves():
    env = AirHockeyParallelEnv()
    serves = {tuple(env.reset(seed=seed)[0]["home"][:2]) for seed in range(5)}
    assert len(serves) == 5


def test_reward_terms_sum_to_the_reward_on_every_step():
    # Launched serves make goals, concedes and own-zone entries happen within a few hundred steps.
    config = EnvConfig(horizon=300, serve=ServeConfig(mode=ServeMode.LAUNCH), reward=RewardConfig(line_crossing=5.0))
    env = AirHockeyParallelEnv(config)
    agents = {"home": RandomWalkAgent(), "away": RandomWalkAgent()}
    observations, _ = env.reset(seed=3)
    seen_nonzero = set()
    for _ in range(600):
        actions = {side: agents[side].act(observations[side]) for side in env.agents}
        observations, rewards, terminations, truncations, infos = env.step(actions)
        for side in C.ROBOTS:
            terms = infos[side]["reward_terms"]
            assert tuple(terms) == REWARD_TERMS
            assert rewards[side] == sum(terms[name] for name in REWARD_TERMS)
            seen_nonzero |= {name for name, value in terms.items() if value != 0.0}
        if any(terminations.values()) or any(truncations.values()):
            observations, _ = env.reset()
    assert {"goal", "concede", "own_zone"} <= seen_nonzero, seen_nonzero


def test_goal_and_hit_rewards_go_to_the_right_players():
    env = AirHockeyParallelEnv()
    env.reset(seed=0)
    hold = {side: HoldAgent().act(None) for side in C.ROBOTS}
    # A puck rolling into home's held mallet: home hits it, away never does.
    ee = env.sim.data.site_xpos[env.sim.model.site(C.ee_site("home")).id]
    env.sim.set_puck(np.array([ee[0] + 0.15, ee[1] + 0.02]), np.array([-1.0, 0.0]))
    totals = {side: dict.fromkeys(REWARD_TERMS, 0.0) for side in C.ROBOTS}
    vel_at_hit = None
    for _ in range(100):
        _, _, terminations, _, infos = env.step(hold)
        if "home" in infos["home"]["events"].hits and vel_at_hit is None:
            vel_at_hit = env.sim.puck_vel_world  # home's frame is the world's, moved
        for side in C.ROBOTS:
            for name, value in infos[side]["reward_terms"].items():
                totals[side][name] += value
        if terminations["home"]:
            break
    assert totals["home"]["hit"] == 10.0
    assert totals["away"]["hit"] == 0.0
    config = RewardConfig()
    # Paid once, on the puck's velocity at the end of the step the touch began in.
    assert totals["home"]["hit_velocity"] == pytest.approx(
        config.hit_velocity_x * vel_at_hit[0] + config.hit_velocity_y * abs(vel_at_hit[1]))
    assert env.sim.puck_vel_world[0] > 0.0  # it left toward the opponent


def test_the_fault_term_goes_to_the_player_who_faults():
    # Both hold: the served puck rests in the server's half until the server faults (5 s).
    env = AirHockeyParallelEnv(EnvConfig(reward=RewardConfig(fault=-50.0)))
    observations, _ = env.reset(seed=0, options={"server": "away"})
    hold = {side: HoldAgent().act(None) for side in C.ROBOTS}
    totals = dict.fromkeys(C.ROBOTS, 0.0)
    for _ in range(400):
        _, rewards, terminations, _, infos = env.step(hold)
        for side in C.ROBOTS:
            totals[side] += infos[side]["reward_terms"]["fault"]
            assert rewards[side] == sum(infos[side]["reward_terms"].values())
        if terminations["home"]:
            break
    assert infos["home"]["outcome"] == "fault" and infos["home"]["events"].faulter == "away"
    assert totals == {"home": 0.0, "away": -50.0}


def _staging_env(seed):
    """An env with the opponent's end-effector observed, and arm states (q, q_dot), (2, 7)
    each, near home to stage."""
    env = AirHockeyParallelEnv(EnvConfig(opponent_ee_in_obs=True))
    env.reset(seed=0)
    rng = np.random.default_rng(seed)
    return env, C.Q_HOME + rng.normal(0, 0.2, (2, C.N_JOINTS)), rng.normal(0, 0.3, (2, C.N_JOINTS))


def test_mirrored_state_gives_identical_observations():
    env, q, q_dot = _staging_env(1)
    puck, puck_vel, yaw = np.array([-0.31, 0.17]), np.array([0.8, -0.4]), 0.7

    def observe(swap):
        order = [1, 0] if swap else [0, 1]
        env.sim.set_arms(q[order], q_dot[order])
        sign = -1.0 if swap else 1.0
        env.sim.set_puck(sign * puck, sign * puck_vel, yaw=yaw + (np.pi if swap else 0.0))
        return env._observations()

    original, mirrored = observe(False), observe(True)
    np.testing.assert_allclose(original["home"], mirrored["away"], rtol=0, atol=1e-6)
    np.testing.assert_allclose(original["away"], mirrored["home"], rtol=0, atol=1e-6)
    # Everything but the wrapped yaw is bit-identical.
    keep = [i for i in range(original["home"].size) if i != 2]
    np.testing.assert_array_equal(original["home"][keep], mirrored["away"][keep])


def test_each_named_part_of_the_observation_holds_what_it_names():
    env, q, q_dot = _staging_env(2)
    env.sim.set_arms(q, q_dot)
    env.sim.set_puck(np.array([-0.31, 0.17]), np.array([0.8, -0.4]), yaw=0.7)
    home = env._observations()["home"]
    assert home.shape == (L.OBS_SIZE_WITH_OPPONENT_EE,)
    # Home's frame is the world moved to home's base (x along the table, toward away).
    home_base_x = C.BASE_POS_WORLD["home"][0]
    np.testing.assert_allclose(home[L.PUCK_XY], [-0.31 - home_base_x, 0.17], atol=1e-6)
    assert home[L.PUCK_X] == home[L.PUCK_XY][0]
    np.testing.assert_allclose(home[L.PUCK_VEL_XY], [0.8, -0.4], atol=1e-6)
    np.testing.assert_allclose(home[L.Q_PART], q[0], atol=1e-6)
    np.testing.assert_allclose(home[L.Q_DOT_PART], q_dot[0], atol=1e-6)
    np.testing.assert_allclose(home[L.OPPONENT_EE_PART], env.sim.opponent_ee_pos()[0], atol=1e-6)
    np.testing.assert_array_equal(home[L.OPPONENT_EE_XY], home[L.OPPONENT_EE_PART][:2])
    # The parts tile the observation: no float is named twice or left unnamed.
    parts = (L.PUCK_PART, L.Q_PART, L.Q_DOT_PART, L.OPPONENT_EE_PART)
    assert [(p.start, p.stop) for p in parts] == [(0, 6), (6, 13), (13, 20), (20, 23)]


def test_one_policy_plays_either_side_unchanged():
    """The same seeded policy on home, then on away with the mirrored serve, sees the same game."""
    traces = []
    for side in C.ROBOTS:
        env = AirHockeyParallelEnv()
        env.reset(seed=0)
        sign = 1.0 if side == "home" else -1.0
        env.sim.set_puck(sign * np.array([-0.6, 0.1]), sign * np.array([-0.3, 0.2]), yaw=0.0 if side == "home" else np.pi)
        observations = env._observations()
        player, idle = RandomWalkAgent(), HoldAgent()
        player.reset(seed=5)
        trace = []
        for _ in range(150):
            actions = {side: player.act(observations[side]), C.other(side): idle.act(None)}
            observations, _, terminations, _, _ = env.step(actions)
            trace.append(observations[side])
            assert not terminations[side]
        traces.append(np.array(trace))
    np.testing.assert_allclose(traces[0], traces[1], rtol=0, atol=1e-5)


@pytest.mark.parametrize(
    "bad, message",
    [
        (np.full((2, 7), np.nan), "NaN or inf"),
        (np.full((2, 7), np.inf), "NaN or inf"),
        (np.full((14,), np.nan), "NaN or inf"),
        (np.zeros((13,)), "shape"),
        (np.zeros((7,)), "shape"),
        (np.zeros((2, 7, 1)), "shape"),
        (np.array([["a"] * 7] * 2), "numeric"),
    ],
)
def test_bad_actions_raise_value_error_naming_the_agent(bad, message):
    env = AirHockeyParallelEnv()
    env.reset(seed=0)
    good = HoldAgent().act(None)
    with pytest.raises(ValueError, match=message) as error:
        env.step({"home": good, "away": bad})
    assert "'away'" in str(error.value)


def test_flat_and_agent_api_actions_are_the_same_command():
    """The space is Box(14,) [q_desired(7), q_dot_desired(7)]; the agent API's (2, 7) is its reshape."""
    env = AirHockeyParallelEnv()
    assert env.action_space("home").shape == (14,)
    np.testing.assert_array_equal(env.action_space("home").high[:7], C.Q_MAX.astype(np.float32))
    np.testing.assert_array_equal(env.action_space("home").high[7:], C.Q_DOT_MAX.astype(np.float32))
    traces = []
    for flat in (False, True):
        env.action_space("home").seed(2)
        observations, _ = env.reset(seed=7)
        trace = []
        for _ in range(60):
            sample = env.action_space("home").sample()
            action = sample if flat else sample.reshape(2, 7)
            observations, rewards, *_ = env.step({"home": action, "away": HoldAgent().act(None).reshape(14)})
            trace.append(np.concatenate([observations["home"], observations["away"]]))
        traces.append(np.array(trace))
    np.testing.assert_array_equal(traces[0], traces[1])


def test_missing_or_unknown_agent_key_is_an_error():
    env = AirHockeyParallelEnv()
    env.reset(seed=0)
    good = HoldAgent().act(None)
    with pytest.raises(ValueError, match="missing \\['away'\\]"):
        env.step({"home": good})
    with pytest.raises(ValueError, match="unknown \\['referee'\\]"):
        env.step({"home": good, "away": good, "referee": good})


def test_out_of_range_command_is_clipped_and_counted_as_a_violation():
    env = AirHockeyParallelEnv()
    env.reset(seed=0)
    good = HoldAgent().act(None)
    wild = good.copy()
    wild[0, 3] = 5.0  # joint 4 beyond its 2.0944 rad limit
    _, _, _, _, infos = env.step({"home": wild, "away": good})
    assert infos["home"]["command_clipped"] and infos["home"]["violation"]
    assert infos["home"]["episode_violations"] == 1
    assert not infos["away"]["violation"] and infos["away"]["episode_violations"] == 0


def test_horizon_truncates_and_rules_pick_the_next_server():
    env = AirHockeyParallelEnv(EnvConfig(horizon=10))
    _, infos = env.reset(seed=0)
    assert infos["home"]["server"] == "home"
    hold = {side: HoldAgent().act(None) for side in C.ROBOTS}
    for _ in range(10):
        _, _, terminations, truncations, infos = env.step(hold)
    assert all(truncations.values()) and not any(terminations.values())
    assert infos["home"]["outcome"] == "horizon" and env.agents == []
    with pytest.raises(RuntimeError):
        env.step(hold)
    _, infos = env.reset(options={"server": "away"})
    assert infos["away"]["server"] == "away"


def test_render_rgb_array():
    ok, reason = rendering_available()
    if not ok:
        print(f"rendering unavailable: {reason}")
        pytest.skip(f"no offscreen GL backend (install Mesa EGL, MUJOCO_GL=egl): {reason}")
    env = AirHockeyParallelEnv(EnvConfig(render_width=160, render_height=120), render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    env.close()
    assert frame.shape == (120, 160, 3) and frame.dtype == np.uint8
    assert frame.std() > 10  # an actual picture, not a blank buffer
