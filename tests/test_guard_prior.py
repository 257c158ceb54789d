"""Policy improvement that keeps what the start knows (issue 48): the KL to the zero-offset
prior (hand-computed values, its pull, its temperature) and the guard (paired intervals by
hand, its verdicts, and in a league: a regression rolled back, the best policy shipped and
carried through a resume)."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import pytest
import torch
from safetensors.torch import load_file

from agents.hierarchical.low_level import LowLevel
from agents.rl.replay import Batch
from agents.tsac import EntropyBonus, PolicyPrior, TerminationValue, TsacConfig, TsacForm, TsacLearner
from agents.tsac import losses
from agents.tsac.config import Precision
from agents.tsac.option_frame import OptionFrame, option_box
from league.guard import Action, Evaluation, GuardConfig, judge, mean_interval, paired_interval
from league.service import League, LeagueConfig

BOX = option_box(OptionFrame.BASELINE, LowLevel.SKILLS.extra_box)
PRIOR_STD = 0.2


def prior_learner(**overrides) -> TsacLearner:
    """1-D state, 4-D baseline-frame options; Q(s, w) = 3 everywhere (zero critic weights, last
    bias 3); the actor's pre-squash Gaussian is N(0.3, exp(-1.5)^2) in every dimension."""
    config = TsacConfig(obs_dim=1, option_low=BOX[0], option_high=BOX[1], option_frame=OptionFrame.BASELINE,
                        low_level=LowLevel.SKILLS, hidden=(1,), gamma=0.9, initial_alpha=0.4, buffer_size=64,
                        critic_warmup=0, actor_warmup=0, termination_warmup=0, fixed_beta=0.5,
                        prior=PolicyPrior.ZERO_OFFSET, precision=Precision.FLOAT32, **{"prior_std": PRIOR_STD, **overrides})
    learner = TsacLearner(config, seed=0)
    with torch.no_grad():
        for critic in (learner.critic, learner.critic_target):
            for w in critic.weights:
                w.zero_()
            for b in critic.biases:
                b.zero_()
            critic.biases[-1].fill_(3.0)
        actor = learner.actor.net
        actor.weights[0].zero_()
        actor.biases[0].fill_(1.0)  # the hidden unit is 1 for every s
        actor.weights[1].copy_(torch.tensor([[[0.3] * 4 + [0.0] * 4]]))  # mean 0.3, raw log_std 0
        actor.biases[1].zero_()
    return learner


def kl_by_hand(mean: float, log_std: float, dims: int = 4) -> float:
    sigma2, p2 = math.exp(2 * log_std), PRIOR_STD**2
    return dims * 0.5 * (sigma2 / p2 + mean**2 / p2 - 1 - math.log(sigma2 / p2))


def test_prior_kl_by_hand():
    zero = losses.prior_kl(torch.zeros(2, 3), torch.full((2, 3), math.log(PRIOR_STD)), PRIOR_STD)
    assert zero.tolist() == pytest.approx([0.0, 0.0], abs=1e-6)
    # mean one prior std away, spread as the prior's: 1/2 nat a dimension
    one = losses.prior_kl(torch.full((1, 3), PRIOR_STD), torch.full((1, 3), math.log(PRIOR_STD)), PRIOR_STD)
    assert one.tolist() == pytest.approx([1.5], abs=1e-6)
    # twice the prior's spread at the zero mean: 1/2 (4 - 1 - ln 4) = 0.8069 a dimension
    wide = losses.prior_kl(torch.zeros(1, 1), torch.full((1, 1), math.log(2 * PRIOR_STD)), PRIOR_STD)
    assert float(wide) == pytest.approx(0.5 * (3 - math.log(4)), abs=1e-6)


def test_the_critic_target_carries_the_kl_of_the_next_state():
    """y = r + gamma (1 - d) [(1 - b) Q'(s', w) + b Q'(s', w') - alpha KL(pi(.|s') || p)]."""
    learner = prior_learner()
    batch = Batch.one_step(torch.tensor([[0.2], [0.4]]), torch.zeros(2, 4), torch.zeros(2, 4),
                           torch.tensor([1.0, -1.0]), torch.tensor([[0.3], [0.5]]), torch.tensor([0.0, 1.0]))
    targets = learner.targets(batch, noise=torch.zeros(2, 4))
    kl = kl_by_hand(0.3, -1.5)
    assert targets.y.tolist() == pytest.approx([1.0 + 0.9 * (3.0 - 0.4 * kl), -1.0], abs=1e-5)


def test_without_a_soft_term_the_critic_target_is_the_plain_return():
    learner = prior_learner(entropy_bonus=EntropyBonus.NONE)
    batch = Batch.one_step(torch.tensor([[0.2]]), torch.zeros(1, 4), torch.zeros(1, 4), torch.tensor([1.0]),
                           torch.tensor([[0.3]]), torch.tensor([0.0]))
    assert learner.targets(batch, noise=torch.zeros(1, 4)).y.tolist() == pytest.approx([1.0 + 0.9 * 3.0])


def _fill(learner: TsacLearner, rows: int = 64) -> None:
    g = torch.Generator().manual_seed(0)
    learner.add_batch(Batch.one_step(torch.randn(rows, 1, generator=g), torch.zeros(rows, 4), torch.zeros(rows, 4),
                                     torch.zeros(rows), torch.randn(rows, 1, generator=g), torch.zeros(rows)))


def test_under_a_flat_critic_the_actor_is_pulled_onto_the_prior():
    """Q is the same for every option: the actor's only gradient is the KL's, so its mean goes
    to the zero offset (the baseline's own call) and its spread to the prior's."""
    learner = prior_learner(actor_lr=1e-2, critic_lr=1e-12, prior_kl_target=0.01)
    _fill(learner)
    obs = torch.zeros(8, 1)
    with torch.no_grad():
        before = float(losses.prior_kl(*learner.actor.distribution(obs), PRIOR_STD).mean())
    for _ in range(400):
        learner.update()
    with torch.no_grad():
        mean, log_std = learner.actor.distribution(obs)
    assert before == pytest.approx(kl_by_hand(0.3, -1.5), rel=1e-5)
    assert mean.abs().max() < 0.05
    assert log_std.exp().flatten().tolist() == pytest.approx([PRIOR_STD] * 32, rel=0.1)
    assert float(losses.prior_kl(mean, log_std, PRIOR_STD).mean()) < 0.05 * before
    assert learner.actor.mode(obs).abs().max() < 0.05 * max(BOX[1])  # the mean option: the baseline's call


@pytest.mark.parametrize("mean, rises", [(0.3, True), (0.0, False)])
def test_the_temperature_rises_only_while_the_policy_is_farther_than_the_target(mean, rises):
    learner = prior_learner(prior_kl_target=0.5, alpha_lr=1e-2)
    with torch.no_grad():
        learner.actor.net.weights[1][0, 0, :4] = mean
        learner.actor.net.weights[1][0, 0, 4:] = math.atanh((math.log(PRIOR_STD) + 5) / 3.5 - 1)  # sigma = prior
    _fill(learner)
    kl = learner.update().prior_kl
    assert kl == pytest.approx(kl_by_hand(mean, math.log(PRIOR_STD)), abs=1e-4)
    assert (learner.alpha > 0.4) is rises


# ------------------------------------------------- a prior as wide as the shot allows
NARROW = (0.01, 0.01, 0.04, 0.2)  # (x, y) 1.5 mm and rho 0.02 rad of the box, eta as before


def test_a_per_entry_prior_kl_by_hand():
    std = torch.tensor([0.2, 0.01])
    # each mean one of its own prior's std away, spread as the prior's: 1/2 nat an entry
    assert float(losses.prior_kl(std.unsqueeze(0), torch.log(std).unsqueeze(0), std)) == pytest.approx(1.0, abs=1e-5)
    # a 0.02 offset costs 0.005 nats under the wide prior and 2 nats under the narrow one
    kl = losses.prior_kl(torch.tensor([[0.02, 0.0], [0.0, 0.02]]), torch.log(std).expand(2, 2), std)
    assert kl.tolist() == pytest.approx([0.5 * 0.02**2 / 0.2**2, 2.0], abs=1e-5)


def test_a_per_entry_prior_pulls_each_entry_onto_its_own_spread():
    learner = prior_learner(actor_lr=1e-2, critic_lr=1e-12, prior_kl_target=0.01, prior_std=NARROW)
    assert learner.prior_std.tolist() == pytest.approx(NARROW)
    _fill(learner)
    for _ in range(2000):
        learner.update()
    with torch.no_grad():
        mean, log_std = learner.actor.distribution(torch.zeros(8, 1))
    for entry, std in enumerate(NARROW):
        assert log_std[:, entry].exp().tolist() == pytest.approx([std] * 8, rel=0.15), entry
    assert mean.abs().max() < 0.01


def test_the_cloned_start_is_the_prior_entry_by_entry():
    """Cloned on the baseline's calls (the zero offset), the actor's mean is the zero offset and
    its spread the prior's in every entry: it starts with a KL of ~0 and explores the aim no
    wider than the prior."""
    learner = prior_learner(prior_std=NARROW, actor_lr=1e-2)
    g = torch.Generator().manual_seed(1)
    rows = 256
    learner.add_demos(Batch.one_step(torch.randn(rows, 1, generator=g), torch.zeros(rows, 4), torch.zeros(rows, 4),
                                     torch.zeros(rows), torch.randn(rows, 1, generator=g), torch.zeros(rows)), 0.5)
    first, last = learner.behaviour_clone(800)
    with torch.no_grad():
        mean, log_std = learner.actor.distribution(torch.randn(16, 1, generator=g))
    assert last < 0.01 * first
    assert log_std.exp().mean(0).tolist() == pytest.approx(NARROW, rel=0.1)
    assert float(losses.prior_kl(mean, log_std, learner.prior_std).mean()) < 0.05


def test_the_prior_needs_the_baseline_frame_and_the_code_form():
    with pytest.raises(ValueError, match="option_frame 'baseline'"):
        TsacConfig(prior=PolicyPrior.ZERO_OFFSET)
    with pytest.raises(ValueError, match="prior_std"):
        replace(prior_learner().config, prior_std=0.0)
    with pytest.raises(ValueError, match="one per option entry"):
        replace(prior_learner().config, prior_std=(0.2, 0.2, 0.2))
    with pytest.raises(ValueError, match="least spread"):  # the actor cannot be narrower than exp(-5)
        replace(prior_learner().config, prior_std=(0.005, 0.01, 0.04, 0.2))
    with pytest.raises(ValueError, match="code form"):
        replace(prior_learner().config, form=TsacForm.LITERAL, termination_value=TerminationValue.MONTE_CARLO)


def test_restore_policy_puts_the_weights_back_and_resets_their_moments():
    learner = prior_learner(actor_lr=1e-2)
    _fill(learner)
    saved = {k: v.clone() for k, v in learner.policy_tensors().items()}  # on the CPU they are the weights
    for _ in range(5):
        learner.update()
    assert not torch.equal(learner.actor.net.weights[1].detach(), saved["actor.net.weights.1"])
    learner.restore_policy(saved)
    for name, tensor in learner.policy_tensors().items():
        assert torch.equal(tensor, saved[name]), name
    assert all(p not in learner.policy_opt.state for p in learner.actor.parameters())
    assert learner.critic_opt.state  # the critics keep what they learned
    learner.update()  # and the step goes on from fresh moments


# ---------------------------------------------------------------------- the guard's math
def test_intervals_by_hand():
    iv = mean_interval([1.0, 2.0, 3.0], 0.9)  # sd 1, t(0.95, 2) = 2.919986
    assert (iv.mean, iv.low, iv.high) == pytest.approx((2.0, 2.0 - 2.919986 / math.sqrt(3), 2.0 + 2.919986 / math.sqrt(3)))
    same = paired_interval([1, 0, 2], [1, 0, 2], 0.9)
    assert (same.mean, same.low, same.high) == (0.0, 0.0, 0.0)
    assert math.isinf(mean_interval([1.0], 0.9).high)
    with pytest.raises(ValueError, match="same episodes"):
        paired_interval([1, 0], [1], 0.9)


def _ev(diffs, faults=None) -> Evaluation:
    return Evaluation(tuple(float(d) for d in diffs), tuple(float(f) for f in (faults or [0] * len(diffs))))


def test_the_guards_verdicts():
    cfg = GuardConfig(enabled=True)
    start = _ev([0, 0, 0, 0, 1, 0])
    assert judge(_ev([1, 1, 1, 1, 1, 1]), start, start, cfg).action is Action.BEST  # +0.83, interval above 0
    # a higher mean that the interval does not confirm (+0.33 [-0.09, +0.76]) is not a new best
    assert judge(_ev([0, 1, 0, 1, 1, 0]), start, start, cfg).action is Action.KEPT
    worse = _ev([-1, -1, -2, -1, 0, -1])
    verdict = judge(worse, start, start, cfg)
    assert verdict.action is Action.ROLLBACK and verdict.vs_best.high < 0
    assert verdict.vs_start.mean == pytest.approx(-7 / 6)
    assert judge(worse, start, start, replace(cfg, rollback=False)).action is Action.KEPT
    # one concede in six is not a measured regression: kept, not rolled back
    assert judge(_ev([0, 0, -1, 0, 1, 0]), start, start, cfg).action is Action.KEPT
    with pytest.raises(ValueError, match="confidence"):
        GuardConfig(confidence=1.0)


# ---------------------------------------------------------------------- the guard in a league
SKILLS_TINY = TsacConfig(option_low=BOX[0], option_high=BOX[1], option_frame=OptionFrame.BASELINE,
                         low_level=LowLevel.SKILLS, hidden=(16, 16), batch_size=32, buffer_size=5_000,
                         critic_warmup=100, actor_warmup=100, termination_warmup=100, fixed_beta=0.05,
                         prior=PolicyPrior.ZERO_OFFSET, initial_alpha=0.05, alpha_lr=3e-4, actor_lr=3e-3)


def guarded_league(run_dir: Path, **kw) -> LeagueConfig:
    settings = dict(run_dir=run_dir, pool_size=2, preset="skills", epochs=3, steps_per_epoch=150, workers=1,
                    pretrain_epochs=1, eval_episodes=2, learner=SKILLS_TINY, horizon=150, publish_every=50, local=True,
                    guard=GuardConfig(enabled=True))
    settings.update(kw)
    return LeagueConfig(**settings)


class ScriptedEvaluations:
    """The evaluation's results in a given order (the guard's logic under known outcomes; the
    real evaluation runs in `test_a_guarded_league_evaluates_its_start_and_ships_a_playable_best`)."""

    def __init__(self, diffs: list[list[int]]) -> None:
        self.diffs = list(diffs)

    def __call__(self, league: League):
        from league.workers import EpisodeStats

        return [EpisodeStats("baseline", {"goals": max(d, 0), "concedes": max(-d, 0), "faults": 0}, 0, False)
                for d in self.diffs.pop(0)]


def test_a_regression_rolls_back_to_the_best_and_the_best_is_shipped(tmp_path, monkeypatch):
    # start 0; epoch 1 better (best); epoch 2 clearly worse (rollback to epoch 1); epoch 3 level with the best
    script = ScriptedEvaluations([[0, 0], [1, 1], [-3, -2], [1, 1]])
    monkeypatch.setattr(League, "_evaluate", lambda self: script(self))
    monkeypatch.setattr("league.guard.mean_interval", _interval_without_t)
    league = League(guarded_league(tmp_path / "run"))
    policies = {}
    end_epoch = League._end_epoch

    def spy(self):
        policies[self.epoch + 1] = _copy(self.learner.policy_tensors())  # what the epoch's evaluation saw
        end_epoch(self)
        policies[f"after {self.epoch}"] = _copy(self.learner.policy_tensors())

    monkeypatch.setattr(League, "_end_epoch", spy)
    rows = league.run()
    assert [r["guard"] for r in rows] == ["best", "rollback", "kept"]
    assert [int(r["best_epoch"]) for r in rows] == [1, 1, 1]
    assert float(rows[1]["vs_start"]) == pytest.approx(-2.5)
    for name, tensor in policies["after 2"].items():  # rolled back: the learner holds epoch 1's policy
        assert torch.equal(tensor, policies[1][name]), name
    assert not all(torch.equal(policies[2][k], policies[1][k]) for k in policies[1])
    shipped = tmp_path / "run" / "best"
    assert (shipped / "latest").read_text().strip() == "ckpt-e0001"
    weights = load_file(str(shipped / "ckpt-e0001" / "policy.safetensors"))
    for name, tensor in weights.items():
        assert torch.equal(tensor, policies[1][name]), name
    from league.plot_league import plot_league  # the curves against the teacher and the start draw from these rows

    assert plot_league(tmp_path / "run").stat().st_size > 10_000


def _copy(tensors: dict) -> dict:
    return {k: v.clone() for k, v in tensors.items()}


def _interval_without_t(values, confidence):
    """Two episodes give a t interval too wide to call anything (t(0.95, 1) = 6.3): the
    scripted test judges by the plain mean with a zero-width interval."""
    from league.guard import Interval

    mean = sum(values) / len(values)
    return Interval(mean, mean, mean)


def test_a_guarded_league_evaluates_its_start_and_ships_a_playable_best(tmp_path):
    """Real evaluations on the real table (two episodes an epoch against the baseline), a
    resume that carries the guard's state, and the shipped best played as an agent."""
    from agents.registry import make_agent
    from league.match import MatchConfig, play_match

    run = tmp_path / "run"
    rows = League(guarded_league(run, epochs=1)).run()
    assert rows[0]["guard"] in ("best", "kept")
    resumed = League(replace(guarded_league(run), epochs=2), resume=True)
    assert resumed.guard is not None and len(resumed.guard.start.diffs) == 2
    rows = resumed.run()
    assert [r["epoch"] for r in rows] == ["1", "2"] and all(r["eval_episodes"] == "2" for r in rows)
    best_epoch = int(rows[-1]["best_epoch"])
    assert (run / "best" / "latest").read_text().strip() == f"ckpt-e{best_epoch:04d}"
    agent = make_agent(str(run / "best"))
    result = play_match(agent, make_agent("baseline"), MatchConfig(steps=100, seed=0))
    assert result.players["home"].violation_steps == 0


# ---------------------------------------------------------------------- the CLI
def test_the_skills_preset_takes_the_prior_and_the_guard_and_flags_win():
    from tests.test_league import _parsed_league_config

    skills = _parsed_league_config("--preset", "skills")
    assert skills.learner.prior is PolicyPrior.ZERO_OFFSET and skills.learner.entropy_bonus is EntropyBonus.NONE
    assert skills.learner.initial_alpha == 2.0 and skills.learner.bc_weight == 0.0
    assert skills.guard == GuardConfig(enabled=True) and skills.eval_episodes == 24
    # issue 41's recipe, one set of flags away
    before = _parsed_league_config("--preset", "skills", "--prior", "none", "--entropy-bonus", "next", "--initial-alpha",
                                   "0.05", "--bc-weight", "0.4", "--no-guard", "--eval-episodes", "4")
    assert before.learner.prior is PolicyPrior.NONE and before.learner.entropy_bonus is EntropyBonus.NEXT
    assert (before.learner.initial_alpha, before.learner.bc_weight, before.guard.enabled) == (0.05, 0.4, False)
    tuned = _parsed_league_config("--preset", "skills", "--prior-kl-target", "1.5", "--prior-std", "0.1",
                                  "--guard-confidence", "0.8", "--no-rollback")
    assert (tuned.learner.prior_kl_target, tuned.learner.prior_std) == (1.5, 0.1)
    narrow = _parsed_league_config("--preset", "skills", "--prior-std", "0.01,0.01,0.04,0.2")
    assert narrow.learner.prior_std == NARROW and narrow.learner.prior_std_per_entry == NARROW
    for config in (tuned, narrow):  # a number and a tuple both travel through league.json
        assert LeagueConfig.from_json(config.to_json()).learner.prior_std == config.learner.prior_std
    assert tuned.guard == GuardConfig(enabled=True, confidence=0.8, rollback=False)
    thesis = _parsed_league_config("--preset", "sl-origin")
    assert thesis.guard == GuardConfig() and thesis.eval_episodes == 4 and thesis.learner.prior is PolicyPrior.NONE


@pytest.mark.parametrize("args, message", [
    (["--prior-kl-target", "0"], "> 0"),
    (["--prior-std", "nan"], "> 0"),
    (["--prior-std", "0.01,-1,0.04,0.2"], "> 0"),
    (["--preset", "skills", "--prior-std", "0.01,0.01"], "one per option entry"),
    (["--guard-confidence", "1"], "in (0, 1)"),
    (["--initial-alpha", "-1"], "> 0"),
    (["--prior", "baseline"], "invalid choice"),
    (["--preset", "sl-origin", "--prior", "zero-offset"], "option_frame 'baseline'"),  # the thesis's table frame
    (["--preset", "skills", "--eval-episodes", "1"], "eval-episodes >= 2"),
    (["--preset", "skills", "--permanent-share", "0.4"], "permanent_share x the permanent opponents"),  # 3 x 0.4 > 1
])
def test_bad_prior_and_guard_flags_are_one_line_errors(args, message, tmp_path, capsys):
    from league.cli import main

    try:  # the parser's own checks exit, the configs' return 2
        code = main(["start", "--run-dir", str(tmp_path / "x"), *args])
    except SystemExit as exc:
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2 and message in err.strip().splitlines()[-1] and "Traceback" not in err
    assert not (tmp_path / "x").exists()
