"""Demonstrations: the baseline's play as option transitions, mixed into the learner's batches."""

import numpy as np
import pytest
import torch

from agents import HoldAgent
from agents.rl.replay import Batch
from agents.tsac import TsacConfig, TsacLearner
from agents.tsac.demos import DemoConfig, collect_demos
from agents.tsac.losses import bc_loss
from controllers.kinematics import ArmKinematics
from envs.obs_layout import Q_PART
from envs.tasks import AirHockeyTaskEnv, Task, TaskConfig


def test_demos_are_the_baseline_end_effector_a_step_ahead_with_the_envs_rewards():
    cfg = TsacConfig()
    env = AirHockeyTaskEnv(TaskConfig(task=Task.GAME), HoldAgent())
    demos = collect_demos(DemoConfig(steps=700), env, cfg.option_frame, seed=5)
    assert demos.obs.shape == (700, 20) and demos.option.shape == (700, 2)
    low, high = torch.tensor(cfg.option_low), torch.tensor(cfg.option_high)
    assert ((demos.option >= low - 1e-6) & (demos.option <= high + 1e-6)).all()
    kinematics = ArmKinematics()
    for t in (0, 10, 350):
        ee = kinematics.ee_pos(demos.next_obs[t, Q_PART].double().numpy())[:2]
        np.testing.assert_allclose(demos.option[t].numpy(), np.clip(ee, cfg.option_low, cfg.option_high), atol=1e-5)
    # Within an episode w_prev is the step before's option; s' of one step is s of the next.
    same_episode = (demos.next_obs[:-1] == demos.obs[1:]).all(dim=1)
    assert same_episode.float().mean() > 0.9
    torch.testing.assert_close(demos.option_prev[1:][same_episode], demos.option[:-1][same_episode])
    # The baseline moves: its options are not one point.
    assert demos.option.std(dim=0).min() > 0.01
    # Rewards are the env's: the same seeded episode replayed gives the same first reward.
    again = collect_demos(DemoConfig(steps=50), env, cfg.option_frame, seed=5)
    torch.testing.assert_close(again.reward, demos.reward[:50])


def test_a_demo_lead_takes_the_end_effector_that_many_steps_ahead_within_its_episode():
    cfg = TsacConfig()
    env = AirHockeyTaskEnv(TaskConfig(task=Task.GAME), HoldAgent())
    one = collect_demos(DemoConfig(steps=400), env, cfg.option_frame, seed=5)
    lead = collect_demos(DemoConfig(steps=400, lead_steps=10), env, cfg.option_frame, seed=5)
    # The same play (the demonstrator is seeded), only the options move.
    torch.testing.assert_close(lead.obs, one.obs)
    torch.testing.assert_close(lead.reward, one.reward)
    same_episode = (one.next_obs[:-1] == one.obs[1:]).all(dim=1)
    ends = [-1, *torch.nonzero(~same_episode).flatten().tolist(), len(one.obs) - 1]
    for start, end in zip(ends[:-1], ends[1:]):  # rows start + 1 .. end are one episode
        for t in (start + 1, (start + end) // 2 + 1, end):
            # the option a step ahead at t + 9 (the episode's last where it ends sooner)
            torch.testing.assert_close(lead.option[t], one.option[min(t + 9, end)])
    assert not torch.equal(lead.option, one.option)
    with pytest.raises(ValueError, match="lead steps"):
        DemoConfig(steps=10, lead_steps=0)


def test_the_learner_draws_its_demo_share_of_every_minibatch():
    cfg = TsacConfig(hidden=(32, 32), batch_size=64, critic_warmup=0, actor_warmup=0, termination_warmup=0,
                     mc_samples=4)
    learner = TsacLearner(cfg)
    n = 500
    own = Batch.one_step(torch.zeros(n, 20), torch.zeros(n, 2), torch.zeros(n, 2), torch.zeros(n), torch.zeros(n, 20),
                         torch.zeros(n))
    learner.add_batch(own)
    marked = own._replace(reward=torch.full((n,), 7.0))
    learner.add_demos(marked, 0.25)
    batch = learner.sample_batch()
    assert batch.obs.shape[0] == 64 and int((batch.reward == 7.0).sum()) == 16
    learner.update()  # an update runs on the mixed batch
    with pytest.raises(ValueError, match="demo fraction"):
        learner.add_demos(marked, 1.0)


def test_demo_config_rejects_bad_values():
    with pytest.raises(ValueError, match="demo steps"):
        DemoConfig(steps=-1)
    with pytest.raises(ValueError, match="demo fraction"):
        DemoConfig(steps=10, fraction=0.0)


def test_training_with_demos_resumes_exactly_as_the_uninterrupted_run(tmp_path):
    from league.train import Trainer, TrainConfig, resume_config

    small = TsacConfig(hidden=(32, 32), batch_size=32, buffer_size=5_000, critic_warmup=150, actor_warmup=150,
                       termination_warmup=150, mc_samples=8)

    def run(name, steps):
        return TrainConfig(run_dir=tmp_path / name, task=Task.HIT, opponent="hold", steps=steps, epoch_steps=300,
                           learner=small, torch_threads=1, seed=4, demos=DemoConfig(steps=200, fraction=0.5))

    full = Trainer(run("full", 700))
    assert len(full.learner.demos) == 200
    full.run(progress=False)
    Trainer(run("split", 350)).run(progress=False)
    resumed = Trainer(resume_config(tmp_path / "split", steps=700), resume=True)
    assert resumed.config.demos == DemoConfig(steps=200, fraction=0.5)
    resumed.run(progress=False)
    assert resumed.learner.updates == full.learner.updates > 0
    for p, q in zip(full.learner.critic.parameters(), resumed.learner.critic.parameters()):
        assert torch.equal(p, q)


def test_flat_sac_takes_no_demos(tmp_path):
    from league.train import TrainConfig

    with pytest.raises(ValueError, match="options for TSAC"):
        TrainConfig(run_dir=tmp_path / "x", algo="sac", demos=DemoConfig(steps=10))


def test_bc_loss_by_hand():
    mean = torch.tensor([[0.1, 0.2], [0.0, 0.0]])
    demo = torch.tensor([[0.3, 0.0], [0.0, 0.0]])
    # row 1: (-0.2 / 0.5)^2 + (0.2 / 0.25)^2 = 0.16 + 0.64; row 2: 0; mean over rows 0.40
    assert float(bc_loss(mean, demo, torch.tensor([0.5, 0.25]))) == pytest.approx(0.40)


def test_behaviour_cloning_fits_the_actors_mean_option_and_moves_nothing_else():
    cfg = TsacConfig(hidden=(64, 64), batch_size=64, mc_samples=4)
    learner = TsacLearner(cfg, seed=3)
    with pytest.raises(RuntimeError, match="needs demonstrations"):
        learner.behaviour_clone(10)
    env = AirHockeyTaskEnv(TaskConfig(task=Task.GAME), HoldAgent())
    demos = collect_demos(DemoConfig(steps=400, lead_steps=10), env, cfg.option_frame, seed=5)
    learner.add_demos(demos, 0.5)
    before = {name: [p.detach().clone() for p in module.parameters()]
              for name, module in (("critic", learner.critic), ("termination", learner.termination))}
    alpha = learner.alpha

    def error() -> float:
        with torch.no_grad():
            return float(bc_loss(learner.actor.mode(demos.obs), demos.option, learner.actor.half_range))

    start = error()
    first, last = learner.behaviour_clone(300)
    assert first == pytest.approx(start, rel=0.3)  # the first minibatch's loss is the whole set's, roughly
    assert error() < 0.2 * start and last < 0.2 * first
    for name, module in (("critic", learner.critic), ("termination", learner.termination)):
        for p, q in zip(before[name], module.parameters()):
            assert torch.equal(p, q), name
    assert learner.alpha == alpha and learner.updates == 0 and not learner.policy_opt.state
    with pytest.raises(ValueError, match="must be > 0"):
        learner.behaviour_clone(0)


def test_a_cloned_start_acts_with_its_policy_at_once_and_is_not_cloned_again_on_resume(tmp_path):
    from league.train import Trainer, TrainConfig, resume_config

    small = TsacConfig(hidden=(32, 32), batch_size=32, buffer_size=5_000, critic_warmup=150, actor_warmup=150,
                       termination_warmup=150, mc_samples=8)

    def run(name, steps, bc_updates=50):
        return TrainConfig(run_dir=tmp_path / name, task=Task.HIT, opponent="hold", steps=steps, epoch_steps=300,
                           learner=small, torch_threads=1, seed=4,
                           demos=DemoConfig(steps=200, lead_steps=10, bc_updates=bc_updates))

    def random_at_first_choice(trainer) -> bool:
        seen, choose = [], trainer.policy.choose
        trainer.policy.choose = lambda obs: (seen.append(trainer.policy.random_options), choose(obs))[1]
        trainer.run(progress=False)
        del trainer.policy.choose
        return seen[0]

    plain = Trainer(run("plain", 100, bc_updates=0))
    assert plain.bc_loss is None and random_at_first_choice(plain)  # the critic warm-up's random options
    full = Trainer(run("full", 700))
    assert full.bc_loss is not None and full.bc_loss[1] < full.bc_loss[0]
    full.run(progress=False)
    split = Trainer(run("split", 350))
    assert not random_at_first_choice(split)  # the cloned actor chooses the options from the first step
    assert split.learner.steps_seen < 700
    resumed = Trainer(resume_config(tmp_path / "split", steps=700), resume=True)
    assert resumed.bc_loss is None and resumed.config.demos.bc_updates == 50
    resumed.run(progress=False)
    assert resumed.learner.updates == full.learner.updates > 0
    for p, q in zip(full.learner.actor.parameters(), resumed.learner.actor.parameters()):
        assert torch.equal(p, q)


def test_behaviour_cloning_needs_demonstrations_and_a_count_of_at_least_zero():
    with pytest.raises(ValueError, match="needs demonstrations"):
        DemoConfig(steps=0, bc_updates=10)
    with pytest.raises(ValueError, match="cloning updates"):
        DemoConfig(steps=10, bc_updates=-1)


def test_league_train_rejects_bc_updates_without_demos(tmp_path, capsys):
    from league.cli import main

    assert main(["train", "--steps", "10", "--bc-updates", "5", "--run-dir", str(tmp_path / "r")]) == 2
    assert "behaviour cloning needs demonstrations" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()


def test_a_bc_weight_keeps_the_actor_on_the_demonstrations_while_it_learns_from_the_critic():
    def trained(bc_weight: float) -> float:
        cfg = TsacConfig(hidden=(32, 32), batch_size=64, critic_warmup=0, actor_warmup=0, termination_warmup=0,
                         mc_samples=4, bc_weight=bc_weight)
        learner = TsacLearner(cfg, seed=2)
        g = torch.Generator().manual_seed(0)
        n = 400
        own = Batch.one_step(torch.randn(n, 20, generator=g), torch.zeros(n, 2), torch.rand(n, 2, generator=g) - 0.5,
                             torch.randn(n, generator=g), torch.randn(n, 20, generator=g), torch.zeros(n))
        learner.add_batch(own)
        demo_option = torch.tensor(cfg.option_low) * 0.8 + torch.tensor(cfg.option_high) * 0.2  # far from the box's centre
        demos = own._replace(option=demo_option.expand(n, 2).clone())
        learner.add_demos(demos, 0.5)
        for _ in range(150):
            learner.update()
        with torch.no_grad():
            return float(bc_loss(learner.actor.mode(demos.obs), demos.option, learner.actor.half_range))

    assert trained(1.0) < 0.5 * trained(0.0)  # measured: 0.20 against 0.69


def test_bc_weight_must_be_a_non_negative_number_and_needs_demonstrations(tmp_path):
    from league.train import TrainConfig

    for bad in (-0.1, float("nan")):
        with pytest.raises(ValueError, match="bc_weight must be >= 0"):
            TsacConfig(bc_weight=bad)
    with pytest.raises(ValueError, match="needs demonstrations"):
        TrainConfig(run_dir=tmp_path / "x", learner=TsacConfig(bc_weight=0.4))
