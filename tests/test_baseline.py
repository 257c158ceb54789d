"""The scripted baseline in the real env: serving, defending, scoring, safety, no chatter."""

import math

import numpy as np
import pytest

from agents import HoldAgent, make_agent
from conftest import sizes
from agents.baseline import WEAK_SKILL, BaselineAgent, BaselineConfig, BaselineSkill, Mode
from agents.baseline.planner import shot_directions
from envs import AirHockeyParallelEnv
from envs import constants as C
from envs.tasks import AirHockeyTaskEnv, Task, TaskConfig
from league.episode import AttackTally


def _run_task(task: Task, episodes: int, agent: BaselineAgent | None = None):
    env = AirHockeyTaskEnv(TaskConfig(task=task), HoldAgent())
    agent = agent or BaselineAgent()
    successes, violations = 0, 0
    for seed in range(episodes):
        obs, _ = env.reset(seed=seed)
        agent.reset(seed=seed)
        for _ in range(600):
            obs, _, terminated, truncated, info = env.step(agent.act(obs))
            violations += info["violation"]
            if terminated or truncated:
                break
        successes += info["success"]
    return successes, violations


def test_serve_a_resting_puck_into_the_opponents_half():
    """50 seeded serves anywhere in the baseline's serve region (robot-frame x 0.81-1.31 m, |y| <= 0.39 m)."""
    successes, violations = _run_task(Task.HIT, 50)
    assert successes >= 45, successes  # >= 90 %
    assert violations == 0


def test_the_weak_baseline_serves_too():
    """Slow, late and seeing the puck with 1 cm of noise, it still lines up and serves (a noisy
    resting puck must not look like a drifting one)."""
    successes, violations = _run_task(Task.HIT, 20, make_agent("baseline-weak"))
    assert successes >= 16, successes
    assert violations == 0


def test_defend_pucks_shot_at_its_goal():
    """20 seeded shots at 1-2 m/s from the opponent's half: stopped or returned."""
    successes, violations = _run_task(Task.DEFEND, 20)
    assert successes >= 14, successes  # >= 70 %
    assert violations == 0


def _bank_shots_conceded(defender, speed: float, shots: int = 20) -> tuple[int, int]:
    """Goals conceded by `defender` (home, starting from home) to bank shots into its goal's
    corner from the opponent's hitting area (robot-frame x 0.9-1.2 m in the away half), and
    its constraint violations."""
    env, opponent = AirHockeyParallelEnv(), HoldAgent()
    goals, violations = 0, 0
    for seed in range(shots):
        rng = np.random.default_rng(seed)
        shooter_puck = np.array([rng.uniform(0.9, 1.2), rng.uniform(-0.3, 0.3)])  # the away side's frame
        _, direction, _ = shot_directions(shooter_puck, True, speed)[1 + seed % 2]  # bank left / right
        env.reset(seed=seed, options={"server": "home"})
        defender.reset(seed=seed)
        away_base_x = C.BASE_POS_WORLD["away"][0]
        env.sim.set_puck(np.array([away_base_x - shooter_puck[0], -shooter_puck[1]]), -speed * direction)
        observations = dict(zip(C.ROBOTS, env.sim.observations()))
        for _ in range(150):
            actions = {"home": defender.act(observations["home"]), "away": opponent.act(observations["away"])}
            observations, _, _, _, infos = env.step(actions)
            violations += infos["home"]["violation"]
            if not env.agents:
                break
        goals += infos["home"]["events"].scorer == "away"
    return goals, violations


@pytest.mark.parametrize("speed", [3.0, 5.0])
def test_defence_stops_bank_shots_faster_than_any_hit_of_its_own(speed):
    """At 2-3x the puck speed the baseline's own hits reach (~1.5 m/s), the same shots that beat a
    mallet held at home get at most one of 20 past the baseline. (Why baseline-vs-baseline goals
    are rare.)"""
    assert _bank_shots_conceded(HoldAgent(), speed)[0] >= 15  # the shots are on target
    goals, violations = _bank_shots_conceded(BaselineAgent(), speed)
    assert goals <= 1 and violations == 0, (goals, violations)


def test_a_defence_that_misjudges_its_line_lets_shots_through():
    """The weak baseline's defend error: the same 20 bank shots at the speed the baseline's own
    strikes leave at (~2 m/s) get past a defence that misjudges the line by 10 cm (std) several
    times, past the exact one at most once; the misjudgement is drawn per defence, seeded."""
    exact, _ = _bank_shots_conceded(BaselineAgent(), 2.0)
    misjudging = BaselineAgent(BaselineConfig(skill=BaselineSkill(defend_error_m=0.10)))
    conceded, violations = _bank_shots_conceded(misjudging, 2.0)
    assert exact <= 1 and conceded >= exact + 4 and violations == 0, (exact, conceded)
    # The same seeds, the same draws: the first 6 shots again, alone.
    assert _bank_shots_conceded(misjudging, 2.0, shots=6) == _bank_shots_conceded(
        BaselineAgent(BaselineConfig(skill=BaselineSkill(defend_error_m=0.10))), 2.0, shots=6)
    with pytest.raises(ValueError):
        BaselineSkill(defend_error_m=-0.01)


def _episodes(home, away, episodes, alternate_serve):
    env = AirHockeyParallelEnv()
    results = []
    for seed in range(episodes):
        server = "away" if alternate_serve and seed % 2 else "home"
        observations, _ = env.reset(seed=seed, options={"server": server})
        home.reset(seed=seed)
        away.reset(seed=1000 + seed)
        violations, steps = 0, 0
        while env.agents:
            actions = {"home": home.act(observations["home"]), "away": away.act(observations["away"])}
            observations, _, _, _, infos = env.step(actions)
            violations += infos["home"]["violation"] + infos["away"]["violation"]
            steps += 1
        events = infos["home"]["events"]
        results.append({
            "server": server, "scorer": events.scorer, "faulter": events.faulter, "violations": violations,
            "mode_changes_per_s": home.mode_changes / (steps * 0.02),
        })
    return results


def test_baseline_scores_against_hold_when_it_serves():
    results = _episodes(BaselineAgent(), HoldAgent(), 20, alternate_serve=False)
    goals = sum(r["scorer"] == "home" for r in results)
    assert goals >= 16, goals  # >= 80 % of its serves
    assert sum(r["violations"] for r in results) == 0


@pytest.mark.parametrize("episodes", sizes(6, 20))
def test_baseline_against_itself_is_safe_clean_and_does_not_chatter(episodes):
    """Serves alternating. Goals are rare (0 in 20 episodes; 1 in 200 seeded episodes, 1 in a
    40-minute match): its defence stops its own shots, see the test above and the README."""
    results = _episodes(BaselineAgent(), BaselineAgent(), episodes, alternate_serve=True)
    faults = sum(r["faulter"] is not None for r in results)
    assert faults * 5 < episodes, faults  # < 20 % of episodes
    assert sum(r["violations"] for r in results) == 0
    # Hysteresis: at most one switch per 15 steps (0.3 s), and in practice far fewer.
    assert max(r["mode_changes_per_s"] for r in results) <= 2.0


def test_hits_leave_along_the_planned_shot():
    """20 serves against `hold`: the first contact comes from a committed hit (never after the
    mallet gave up on it), and the puck leaves along the shot: a bank shot by the calibrated
    bias steeper than the mallet moved (`BaselineConfig.bank_launch_bias_deg`), within a degree
    or two of scatter."""
    env, agent, hold = AirHockeyParallelEnv(), BaselineAgent(), HoldAgent()
    steeper_deg = []  # launch angle minus the mallet's direction, positive toward the shot's rim
    for seed in range(20):
        observations, _ = env.reset(seed=seed, options={"server": "home"})
        agent.reset(seed=seed)
        contact_step, step = None, 0
        while env.agents and step < 400:
            action = agent.act(observations["home"])
            strike = agent.strike
            observations, _, _, _, infos = env.step({"home": action, "away": hold.act(observations["away"])})
            step += 1
            if contact_step is None and "home" in infos["home"]["events"].hits:
                assert agent.mode in (Mode.SMASH, Mode.PREPARE) and strike is not None, (seed, agent.mode)
                assert strike.kind.startswith("bank"), strike.kind  # against hold: always a bank shot
                contact_step, direction = step, strike.direction
            elif contact_step is not None and step == contact_step + 2:
                vx, vy = observations["home"][3:5]
                error = math.degrees(math.atan2(vy, vx) - math.atan2(direction[1], direction[0]))
                steeper_deg.append(error * math.copysign(1.0, direction[1]))
                break
    assert len(steeper_deg) == 20
    bias = agent.config.bank_launch_bias_deg
    assert abs(np.mean(steeper_deg) - bias) <= 0.7 and np.std(steeper_deg) <= 1.2, steeper_deg
    assert np.max(np.abs(np.array(steeper_deg) - bias)) <= 2.5, steeper_deg


def test_strikes_at_a_resting_puck_are_at_the_arms_speed():
    """20 seeded serves of a resting puck on the `challenge` profile: the mallet meets the puck
    at a median >= 1.4 m/s and the puck leaves at a median >= 2.0 m/s (0.1 s after contact, the
    match report's measure), with no constraint violation."""
    env = AirHockeyTaskEnv(TaskConfig(task=Task.HIT), HoldAgent())
    agent = BaselineAgent()
    mallet, out = [], []
    for seed in range(20):
        obs, _ = env.reset(seed=seed)
        agent.reset(seed=seed)
        attack = AttackTally("home")
        for _ in range(300):
            obs, _, terminated, truncated, info = env.step(agent.act(obs))
            assert not info["violation"]
            attack.add_step(info)
            if attack.strike_out_speeds or terminated or truncated:
                break
        assert attack.strike_out_speeds, seed  # every serve is struck
        mallet.append(attack.strike_mallet_speeds[0])
        out.append(attack.strike_out_speeds[0])
    assert np.median(mallet) >= 1.4, sorted(mallet)
    assert np.median(out) >= 2.0, sorted(out)


def test_skill_knob_and_registry():
    assert isinstance(make_agent("baseline"), BaselineAgent)
    weak = make_agent("baseline-weak")
    assert weak.config.skill == WEAK_SKILL and weak.name == "baseline-weak"
    with pytest.raises(ValueError):
        BaselineSkill(hit_speed_fraction=0.0)
    with pytest.raises(ValueError):
        BaselineSkill(reaction_delay_steps=-1)


def test_reaction_delay_delays_what_it_sees():
    agent = BaselineAgent(BaselineConfig(skill=BaselineSkill(reaction_delay_steps=3)))
    agent.reset(seed=0)
    obs = np.zeros(20, dtype=np.float32)
    obs[6:13] = [0, -0.1961, 0, -1.8436, 0, 0.9704, 0]
    seen = []
    for k in range(6):
        obs[0] = 1.0 + 0.01 * k
        agent.act(obs)
        seen.append(agent.tracker.state[0])
    # The first four steps all show the first observation's x; then it lags by three steps.
    assert seen[3] == pytest.approx(1.0, abs=1e-6) and seen[5] < 1.0 + 0.02 + 1e-3
    assert agent.mode in set(Mode)


def test_bad_observation_is_a_value_error():
    agent = BaselineAgent()
    with pytest.raises(ValueError):
        agent.act(np.full(20, np.nan))
    with pytest.raises(ValueError):
        agent.act(np.zeros(5))


def test_a_puck_resting_in_its_own_corner_is_hit_into_the_corner_and_gets_out():
    """10 seeded resting pucks in its corners (behind the planner's near edge, by a long rim),
    where no smash is reachable: a hit into the corner sends the puck back out off the end and
    long rims, fast enough (`BaselineConfig.corner_clear_speed`) to cross the unreachable middle
    band: 7 of 10 reach the opponent's half within 5 s. (9 were measured before the joint QP's
    reset made each scenario independent of the ones before it: the same agent played them in
    turn, and osqp's state carried from one to the next. A fresh agent per scenario plays the same
    under either code, and the QP's reset now equals a fresh one: `tests/test_skills.py`.)"""
    g = C.GEOMETRY
    env, agent, hold = AirHockeyParallelEnv(), BaselineAgent(), HoldAgent()
    cleared, kinds = 0, set()
    for seed in range(10):
        rng = np.random.default_rng(seed)
        x_robot = rng.uniform(g.own_end_x_robot + g.puck_radius + 0.005, 0.63)
        y = rng.choice([-1, 1]) * rng.uniform(0.33, g.half_width - g.puck_radius - 0.005)
        env.reset(seed=seed, options={"server": "home"})
        agent.reset(seed=seed)
        env.sim.set_puck(np.array([C.BASE_POS_WORLD["home"][0] + x_robot, y]), np.zeros(2))
        observations = dict(zip(C.ROBOTS, env.sim.observations()))
        for _ in range(250):
            observations, _, _, _, infos = env.step({"home": agent.act(observations["home"]),
                                                     "away": hold.act(observations["away"])})
            assert not infos["home"]["violation"]
            kinds.add(agent.strike.kind if agent.strike else None)
            if env.sim.puck_pos_world[0] > 0 or not env.agents:
                break
        cleared += bool(env.sim.puck_pos_world[0] > 0)
    assert "corner" in kinds
    assert cleared >= 7, cleared


class _HeldAt:
    """Holds the mallet at (0.65, y) in its own frame, in front of its goal."""

    name = "held"

    def __init__(self, y: float) -> None:
        from controllers.kinematics import ArmKinematics

        self._command = np.stack([ArmKinematics().ik_table_point(np.array([0.65, y])), np.zeros(C.N_JOINTS)])

    def reset(self, seed=None) -> None:
        pass

    def act(self, obs):
        return self._command.copy()


def test_with_the_defender_in_view_the_shot_goes_past_it_and_scores():
    """A defender held at 5 places across its goal, 4 seeded serves each: with the opponent's
    end-effector in the observation, the chosen shot's predicted crossing of the defender's
    line passes it (beyond the contact distance) in >= 18 of 20 (where no shot that passes is
    reachable, the one passing nearest its edge), and scores in >= 16 of 20 (19-20 measured;
    16 of 20 without the defender in view: the straight shot hits a defender at the centre)."""
    from agents.baseline.planner import CONTACT_DISTANCE
    from controllers.skills.tracker import predict_crossing
    from envs import EnvConfig

    env, agent = AirHockeyParallelEnv(EnvConfig(opponent_ee_in_obs=True)), BaselineAgent()
    goals = passing = 0
    for y in (-0.2, -0.1, 0.0, 0.1, 0.2):
        defender = _HeldAt(y)
        for seed in range(4):
            observations, _ = env.reset(seed=seed, options={"server": "home"})
            agent.reset(seed=seed)
            checked = False
            while env.agents:
                action = agent.act(observations["home"])
                if agent.skills.lined_up and not checked:
                    strike, seen = agent.strike, observations["home"][20:22]
                    np.testing.assert_allclose(seen, [2 * C.BASE_POS_WORLD["away"][0] - 0.65, -y], atol=2e-3)
                    puck = strike.hit + strike.direction * CONTACT_DISTANCE
                    crossing = predict_crossing(tuple(puck), tuple(2.25 * strike.direction), float(seen[0]),
                                                agent.config.tracker, 4.0)
                    passing += crossing is not None and abs(crossing.y - seen[1]) > CONTACT_DISTANCE
                    checked = True
                observations, _, _, _, infos = env.step({"home": action, "away": defender.act(observations["away"])})
            assert checked
            goals += infos["home"]["events"].scorer == "home"
    assert passing >= 18 and goals >= 16, (passing, goals)


def test_shots_at_its_goal_are_returned_with_pace():
    """20 seeded straight shots at its goal at 1.5-3 m/s: returned into the opponent's half in
    >= 16 (20 measured) at a median >= 0.8 m/s 0.1 s after the block (1.05 measured; a mallet
    waiting at rest returned them at 0.73: the soft mallet contact keeps ~0.45 of the speed)."""
    from league.episode import AttackTally

    env, agent, hold = AirHockeyParallelEnv(), BaselineAgent(), HoldAgent()
    returned, speeds = 0, []
    for seed in range(20):
        rng = np.random.default_rng(100 + seed)
        start = np.array([rng.uniform(1.7, 2.2), rng.uniform(-0.35, 0.35)])  # home's frame, away's half
        aim = np.array([C.GEOMETRY.own_end_x_robot, rng.uniform(-0.1, 0.1)])
        env.reset(seed=seed, options={"server": "home"})
        agent.reset(seed=seed)
        env.sim.set_puck(start + C.BASE_POS_WORLD["home"][:2], (aim - start) / np.linalg.norm(aim - start) * rng.uniform(1.5, 3.0))
        observations = dict(zip(C.ROBOTS, env.sim.observations()))
        tally, touched = AttackTally("home"), False
        for _ in range(200):
            observations, _, _, _, infos = env.step({"home": agent.act(observations["home"]),
                                                     "away": hold.act(observations["away"])})
            assert not infos["home"]["violation"]
            tally.add_step(infos["home"])
            touched |= "home" in infos["home"]["events"].hits
            if (touched and env.sim.puck_pos_world[0] > 0) or not env.agents:
                break
        returned += touched and env.sim.puck_pos_world[0] > 0
        speeds += tally.block_return_speeds[:1]
    assert returned >= 16 and np.median(speeds) >= 0.8, (returned, np.median(speeds))
