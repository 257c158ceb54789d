"""RLlib trains on the env unchanged: its PettingZoo wrapper, its default models, PPO and SAC.

One training iteration of each, multi-agent with one policy per side and with one shared
policy for both (self-play: each side observes and acts in its own frame), on the test
session's Ray (token authentication as Ray defaults it). The algorithm samples in the driver
(no env-runner actors), so the two-CPU test cluster is never oversubscribed.
"""

import numpy as np
import pytest
import torch

from league.rllib_env import RLLIB_ENV_NAME, make_rllib_env, policy_mapping, register_rllib_env


def _weights(algo, module_id):
    module = algo.learner_group._learner.module[module_id]
    return {name: p.detach().clone() for name, p in module.named_parameters()}


def _tiny(algo_name, mapping):
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.algorithms.sac import SACConfig

    policies, mapping_fn = policy_mapping(mapping)
    if algo_name == "ppo":
        config = PPOConfig().training(train_batch_size_per_learner=128, minibatch_size=64, num_epochs=1)
        fragment = 64
    else:
        config = SACConfig().training(
            num_steps_sampled_before_learning_starts=64, train_batch_size_per_learner=32,
            replay_buffer_config={"type": "MultiAgentEpisodeReplayBuffer", "capacity": 2000})
        fragment = 48
    return (config.environment(RLLIB_ENV_NAME)
            .env_runners(num_env_runners=0, rollout_fragment_length=fragment)
            .multi_agent(policies=policies, policy_mapping_fn=mapping_fn)
            .debugging(seed=0))


@pytest.mark.parametrize("algo_name", ["ppo", "sac"])
@pytest.mark.parametrize("mapping", ["per-side", "shared"])
def test_rllib_trains_one_iteration_on_the_pettingzoo_env(ray_cluster, algo_name, mapping):
    register_rllib_env()
    algo = _tiny(algo_name, mapping).build_algo()
    try:
        modules = ["home", "away"] if mapping == "per-side" else ["shared"]
        before = {m: _weights(algo, m) for m in modules}
        # SAC learns only once its replay holds 64 steps: two iterations get it there.
        for _ in range(1 if algo_name == "ppo" else 2):
            result = algo.train()
        assert result["env_runners"]["num_env_steps_sampled_lifetime"] > 0
        for m in modules:
            after = _weights(algo, m)
            changed = [n for n in after if not torch.equal(after[n], before[m][n])]
            assert changed, f"no weight of module {m!r} changed in {algo_name}"
            assert all(torch.isfinite(p).all() for p in after.values())
    finally:
        algo.stop()


def test_policy_mapping_names_every_side_and_rejects_unknown_mappings():
    policies, fn = policy_mapping("per-side")
    assert policies == {"home", "away"} and fn("away", None) == "away"
    policies, fn = policy_mapping("shared")
    assert policies == {"shared"} and fn("home", None) == fn("away", None) == "shared"
    with pytest.raises(ValueError, match="mapping"):
        policy_mapping("league")


def test_env_config_is_an_env_config_as_json():
    env = make_rllib_env({"opponent_ee_in_obs": True, "physics": "real-table"})
    assert env.get_observation_space("home").shape == (23,)
    with pytest.raises(ValueError, match="nonsense"):
        make_rllib_env({"nonsense": 1})


def test_the_rllib_wrapper_sees_flat_boxes():
    from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv

    from envs import AirHockeyParallelEnv

    env = ParallelPettingZooEnv(AirHockeyParallelEnv())
    obs, _ = env.reset(seed=0)
    assert set(obs) == {"home", "away"} and obs["home"].shape == (20,)
    assert set(env.action_space.keys()) == {"home", "away"}
    actions = {agent: env.get_action_space(agent).sample() for agent in obs}
    assert all(a.shape == (14,) for a in actions.values())
    obs, rewards, terminateds, truncateds, _ = env.step(actions)
    assert np.isfinite(obs["away"]).all() and "__all__" in terminateds
