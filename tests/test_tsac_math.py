"""TSAC's targets and losses against values computed by hand, the squashed Gaussian against
torch.distributions, and the termination's invariants."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest
import torch
from torch.distributions import Normal, TransformedDistribution
from torch.distributions.transforms import AffineTransform, TanhTransform

from agents.flat_sac import flat_sac_config
from agents.rl.networks import SquashedGaussianActor, TerminationNet
from agents.rl.replay import Batch
from agents.tsac import EntropyBonus, TerminalValue, TerminationValue, TsacConfig, TsacForm, TsacLearner
from agents.tsac import losses
from agents.tsac.config import Precision

GAMMA = 0.9
ALPHA = 0.4


def tiny_learner(**overrides) -> TsacLearner:
    """1-D state, 1-D option in [-1, 1], one hidden unit, weights set so that
    Q1(s, w) = s + w + 2, Q2(s, w) = 2 s + w + 2 (positive pre-activations: ReLU is the
    identity), the actor's Gaussian is N(0.5, exp(-1.5)^2) for every s, beta = 0.5."""
    overrides = {"termination_value": TerminationValue.MONTE_CARLO} | overrides  # the thesis's V unless asked
    config = TsacConfig(obs_dim=1, option_low=(-1.0,), option_high=(1.0,), hidden=(1,), gamma=GAMMA,
                        initial_alpha=ALPHA, mc_samples=4, buffer_size=16, critic_warmup=0, actor_warmup=0,
                        termination_warmup=0, precision=Precision.FLOAT32, **overrides)
    learner = TsacLearner(config, seed=0)
    with torch.no_grad():
        for critic in (learner.critic, learner.critic_target):
            critic.weights[0].copy_(torch.tensor([[[1.0], [1.0]], [[2.0], [1.0]]]))  # (2, in=2, 1)
            critic.biases[0].fill_(2.0)
            critic.weights[1].fill_(1.0)
            critic.biases[1].fill_(0.0)
        actor = learner.actor.net
        actor.weights[0].zero_()
        actor.biases[0].fill_(1.0)  # the hidden unit is 1 for every s
        actor.weights[1].copy_(torch.tensor([[[0.5, 0.0]]]))  # mean 0.5, raw log_std 0
        actor.biases[1].zero_()
        for p in learner.termination.parameters():
            p.zero_()  # logit 0: beta = 0.5
    return learner


BATCH = Batch.one_step(
    obs=torch.tensor([[0.2], [0.4]]),
    option_prev=torch.tensor([[0.0], [0.0]]),
    option=torch.tensor([[0.1], [-0.2]]),
    reward=torch.tensor([1.0, -1.0]),
    next_obs=torch.tensor([[0.3], [0.5]]),
    done=torch.tensor([0.0, 1.0]),
)
KEEP = torch.tensor([[True, False, True, False], [False, False, False, True]])


def _random_batch(rows: int = 64) -> Batch:
    """Seeded random one-step rows (obs 4, option 2) for the learner tests that only need data."""
    g = torch.Generator().manual_seed(0)
    return Batch.one_step(torch.randn(rows, 4, generator=g), torch.rand(rows, 2, generator=g),
                          torch.rand(rows, 2, generator=g), torch.randn(rows, generator=g),
                          torch.randn(rows, 4, generator=g), torch.zeros(rows))


# By hand: log_std = -5 + 0.5 * 7 * (tanh(0) + 1) = -1.5; with zero noise the fresh option is
# tanh(0.5), and log pi = -log_std - log(2 pi)/2 - log(1 - tanh(0.5)^2) - log(half range 1).
LOG_STD = -1.5
MEAN_OPTION = math.tanh(0.5)
LOG_PI = -LOG_STD - 0.5 * math.log(2 * math.pi) - math.log(1 - math.tanh(0.5) ** 2)


def q1(s, w):
    return s + w + 2.0


def hand_values(entropy_next: bool):
    s2, w, kept_counts = (0.3, 0.5), (0.1, -0.2), (2, 1)
    q_kept = [q1(a, b) for a, b in zip(s2, w)]  # min(Q1, Q2) = Q1 for s > 0
    q_fresh = [q1(a, MEAN_OPTION) - (ALPHA * LOG_PI if entropy_next else 0.0) for a in s2]
    v = [(k * qk + (4 - k) * qf) / 4 for k, qk, qf in zip(kept_counts, q_kept, q_fresh)]
    u = [0.5 * qk + 0.5 * vi for qk, vi in zip(q_kept, v)]
    return q_kept, v, u


def test_critic_target_and_v_estimate_by_hand():
    learner = tiny_learner(form=TsacForm.LITERAL)
    q_kept, v, u = hand_values(entropy_next=True)
    targets = learner.targets(BATCH, keep=KEEP, noise=torch.zeros(5, 1))
    assert targets.beta_next.tolist() == pytest.approx([0.5, 0.5])
    assert targets.v_next.tolist() == pytest.approx(v, abs=1e-5)
    y = [1.0 + GAMMA * u[0], -1.0]  # the second transition is terminal
    assert targets.y.tolist() == pytest.approx(y, abs=1e-5)
    # The advantage uses the plain V of Eq. 3.21 (no entropy) and adds the bonus 0.1.
    _, v_plain, _ = hand_values(entropy_next=False)
    adv = [qk - vp + 0.1 for qk, vp in zip(q_kept, v_plain)]
    assert targets.advantage.tolist() == pytest.approx(adv, abs=1e-5)
    # Critic loss: 1/2 mean over the batch of the squared errors of both critics.
    s, w = (0.2, 0.4), (0.1, -0.2)
    preds = [[q1(a, b) for a, b in zip(s, w)], [2 * a + b + 2 for a, b in zip(s, w)]]
    expected = 0.5 * sum(sum((p - t) ** 2 for p, t in zip(row, y)) / 2 for row in preds)
    loss = losses.critic_loss(learner.critic(BATCH.obs, BATCH.option), targets.y)
    assert float(loss.detach()) == pytest.approx(expected, abs=1e-5)
    # Termination loss: mean of beta * A with beta = 0.5.
    beta = learner.termination(BATCH.next_obs, BATCH.option)
    assert float(losses.termination_loss(beta, targets.advantage).detach()) == pytest.approx(0.5 * sum(adv) / 2, abs=1e-6)


def test_entropy_bonus_current_is_eq_3_4_literally():
    learner = tiny_learner(entropy_bonus=EntropyBonus.CURRENT, form=TsacForm.LITERAL)
    _, _, u = hand_values(entropy_next=False)
    # -alpha log pi(w_t | s_t) of the stored option: invert the squashing by hand.
    log_pi_w = [
        -0.5 * ((math.atanh(w) - 0.5) / math.exp(LOG_STD)) ** 2 - LOG_STD - 0.5 * math.log(2 * math.pi)
        - math.log(1 - w**2)
        for w in (0.1, -0.2)
    ]
    targets = learner.targets(BATCH, keep=KEEP, noise=torch.zeros(5, 1))
    y = [1.0 + GAMMA * u[0] - ALPHA * log_pi_w[0], -1.0 - ALPHA * log_pi_w[1]]
    assert targets.y.tolist() == pytest.approx(y, abs=1e-4)


@pytest.mark.parametrize("adv_bonus", [0.1, 0.01])
def test_code_form_target_and_clipped_advantage_by_hand(adv_bonus):
    """Thesis code: y = r + gamma (1 - d) [(1 - b) Q'(s', w) + b Q'(s', w') - alpha log pi(w'|s')];
    A = clip(Q'(s', w~) - mean_m Q'(s', w'_m) + v, +-5 v), w~ = w where kept, else w'."""
    learner = tiny_learner(adv_bonus=adv_bonus)
    keep = torch.tensor([True, False])
    targets = learner.targets(BATCH, noise=torch.zeros(2 + 2 * 4, 1), keep=keep)
    s2, w = (0.3, 0.5), (0.1, -0.2)
    q_kept = [q1(a, b) for a, b in zip(s2, w)]
    q_new = [q1(a, MEAN_OPTION) for a in s2]  # zero noise: every fresh option is the mean
    u0 = 0.5 * q_kept[0] + 0.5 * q_new[0] - ALPHA * LOG_PI
    assert targets.y.tolist() == pytest.approx([1.0 + GAMMA * u0, -1.0], abs=1e-5)
    assert targets.v_next.tolist() == pytest.approx(q_new, abs=1e-5)
    bound = 5 * adv_bonus
    adv = [min(max(q_kept[0] - q_new[0] + adv_bonus, -bound), bound), adv_bonus]
    assert adv[0] == (-bound if adv_bonus == 0.01 else pytest.approx(q_kept[0] - q_new[0] + 0.1))
    assert targets.advantage.tolist() == pytest.approx(adv, abs=1e-5)
    assert targets.option_judged.squeeze(1).tolist() == pytest.approx([0.1, MEAN_OPTION], abs=1e-6)


@pytest.mark.parametrize("form", [TsacForm.LITERAL, TsacForm.CODE])
def test_a_worse_option_raises_beta_only_in_the_code_form(form):
    """The collapse: with beta ~ 0.01 and a stored option worse than the policy's options
    (Q increases with w; w = -0.9 vs the mean option 0.46), the literal advantage is
    beta (Q - E Q) + v ~ v > 0 and a descent step lowers beta further; the code form's
    (1 - beta)(Q - E Q) + v < 0 raises it, so the agent can learn to leave a bad option."""
    learner = tiny_learner(form=form)
    with torch.no_grad():
        learner.termination.net.biases[-1].fill_(-4.6)  # beta = 0.01
    batch = BATCH._replace(option=torch.tensor([[-0.9], [-0.9]]), done=torch.zeros(2))
    targets = learner.targets(batch)
    before = learner.termination(batch.next_obs, batch.option).detach()
    beta = learner.termination(batch.next_obs, targets.option_judged)
    losses.termination_loss(beta, targets.advantage).backward()
    with torch.no_grad():
        for p in learner.termination.parameters():
            p -= 10.0 * p.grad
    after = learner.termination(batch.next_obs, batch.option).detach()
    assert bool((after > before).all()) == (form is TsacForm.CODE)


def test_alpha_and_actor_losses_by_hand():
    log_alpha = torch.tensor(math.log(ALPHA), requires_grad=True)
    log_prob = torch.tensor([LOG_PI, LOG_PI - 1.0])
    expected = -ALPHA * ((LOG_PI - 2.0) + (LOG_PI - 1.0 - 2.0)) / 2
    loss = losses.alpha_loss(log_alpha, log_prob, target_entropy=-2.0)
    assert float(loss.detach()) == pytest.approx(expected, abs=1e-6)
    loss.backward()  # d/d log_alpha = the loss itself (alpha = exp(log_alpha))
    assert float(log_alpha.grad) == pytest.approx(expected, abs=1e-6)
    q = torch.tensor([3.0, 1.0])
    assert float(losses.actor_loss(ALPHA, log_prob, q)) == pytest.approx(
        ((ALPHA * LOG_PI - 3.0) + (ALPHA * (LOG_PI - 1.0) - 1.0)) / 2
    )


@pytest.mark.parametrize("form", [TsacForm.CODE, TsacForm.LITERAL])
def test_play_on_terminal_value_by_hand(form):
    """TerminalValue.PLAY_ON: an episode's end is worth its reward plus gamma times the mean
    value on arrival of the batch's live rows — here the one live row's U, so the terminal
    row's y is -1 + gamma U(row 0); the live row's target is what ZERO gives it."""
    zero, play_on = tiny_learner(form=form), tiny_learner(form=form, terminal_value=TerminalValue.PLAY_ON)
    draws = {"noise": torch.zeros(2 + 2 * 4, 1), "keep": torch.tensor([True, False])} if form is TsacForm.CODE \
        else {"noise": torch.zeros(5, 1), "keep": KEEP}
    y_zero, y_on = zero.targets(BATCH, **draws).y.tolist(), play_on.targets(BATCH, **draws).y.tolist()
    u0 = (y_zero[0] - 1.0) / GAMMA
    by_hand = (hand_values(entropy_next=True)[2][0] if form is TsacForm.LITERAL
               else 0.5 * q1(0.3, 0.1) + 0.5 * q1(0.3, MEAN_OPTION) - ALPHA * LOG_PI)
    assert u0 == pytest.approx(by_hand, abs=1e-5)
    assert y_zero[1] == pytest.approx(-1.0)
    assert y_on == pytest.approx([y_zero[0], -1.0 + GAMMA * u0], abs=1e-5)


def test_play_on_value_is_the_live_rows_mean_and_zero_without_them():
    u = torch.tensor([2.0, -4.0, 10.0, 6.0])
    assert float(losses.play_on_value(u, torch.tensor([0.0, 0.0, 1.0, 0.0]))) == pytest.approx((2.0 - 4.0 + 6.0) / 3)
    assert float(losses.play_on_value(u, torch.ones(4))) == 0.0
    y = losses.critic_target(torch.tensor([1.0, 1.0]), torch.tensor([0.0, 1.0]), 0.5, torch.tensor([4.0, 8.0]),
                             terminal_value=torch.tensor(6.0))
    assert y.tolist() == [1.0 + 0.5 * 4.0, 1.0 + 0.5 * 6.0]


def test_beta_one_and_one_sample_is_sac_target():
    """Flat SAC's config: y = r + gamma (1 - d) (min Q'(s', a') - alpha log pi(a'|s'))."""
    config = flat_sac_config(obs_dim=3, hidden=(8, 8), gamma=GAMMA, precision=Precision.FLOAT32, buffer_size=16)
    learner = TsacLearner(config, seed=3)
    g = torch.Generator().manual_seed(0)
    batch = Batch.one_step(torch.randn(5, 3, generator=g), torch.zeros(5, 7), torch.rand(5, 7, generator=g) * 2 - 1,
                           torch.randn(5, generator=g), torch.randn(5, 3, generator=g), torch.tensor([0.0, 1, 0, 0, 1]))
    noise = torch.randn(5, 7, generator=g)
    targets = learner.targets(batch, noise=noise)
    with torch.no_grad():
        mean, log_std = learner.actor.distribution(batch.next_obs)
        a2, logp2 = learner.actor.squash(mean, log_std, noise)
        q = learner.critic_target(batch.next_obs, a2).min(dim=0).values
        y = batch.reward + GAMMA * (1 - batch.done) * (q - learner.alpha * logp2)
    torch.testing.assert_close(targets.y, y, rtol=1e-5, atol=1e-5)


def test_squashed_gaussian_log_prob_matches_torch_distributions():
    torch.manual_seed(0)
    low, high = (0.61, -0.45), (1.31, 0.45)
    actor = SquashedGaussianActor(20, low, high, (64, 64))
    obs = torch.randn(500, 20) * 2
    actions, log_prob = actor.sample(obs, torch.Generator().manual_seed(1))
    mean, log_std = actor.distribution(obs)
    centre = (torch.tensor(high) + torch.tensor(low)) / 2
    half = (torch.tensor(high) - torch.tensor(low)) / 2
    ref = TransformedDistribution(Normal(mean.double(), log_std.exp().double()),
                                  [TanhTransform(cache_size=1), AffineTransform(centre.double(), half.double())])
    u = torch.atanh(((actions.double() - centre) / half).clamp(-1 + 1e-12, 1 - 1e-12))
    ref_log_prob = (ref.base_dist.log_prob(u) - TanhTransform().log_abs_det_jacobian(u, torch.tanh(u))
                    - torch.log(half.double())).sum(-1)
    # Where the squashing is not saturated, float32 inversion is exact enough to compare.
    ok = torch.tanh(u).abs().max(dim=1).values < 0.999
    assert ok.sum() > 400
    torch.testing.assert_close(log_prob.double()[ok], ref_log_prob[ok], rtol=1e-4, atol=1e-3)
    # And against torch's own transformed log-density for the same (float64) actions.
    torch.testing.assert_close(log_prob.double()[ok], ref.log_prob(actions.double()).sum(-1)[ok], rtol=1e-4, atol=1e-3)
    # Our inverse (log_prob of a given action) agrees with the sampler's value.
    torch.testing.assert_close(actor.log_prob(obs, actions)[ok], log_prob[ok], rtol=1e-3, atol=1e-3)
    many, _ = actor.sample(obs.repeat(20, 1))
    assert bool((many >= torch.tensor(low)).all()) and bool((many <= torch.tensor(high)).all())


def test_beta_is_a_probability_even_for_extreme_inputs():
    torch.manual_seed(0)
    net = TerminationNet(20, 2, (32, 32), bias_init=-3.0)
    obs = torch.cat([torch.randn(200, 20), torch.randn(50, 20) * 1e4])
    beta = net(obs, torch.randn(250, 2) * 100)
    assert bool(((beta >= 0) & (beta <= 1)).all())
    # The sigmoid head starts at bias -3: beta near sigmoid(-3) = 0.047 on ordinary inputs.
    assert float(net.net.biases[-1].detach()) == -3.0
    assert 0.02 < float(net(torch.randn(200, 20), torch.randn(200, 2)).mean().detach()) < 0.1


@pytest.mark.parametrize("sign", [+1.0, -1.0])
def test_termination_gradient_lowers_beta_when_the_option_is_better(sign):
    """A > 0 (Q(s', w) > V(s'), plus the bonus): a descent step lowers beta; A < 0 raises it."""
    torch.manual_seed(0)
    net = TerminationNet(4, 2, (16,), bias_init=-1.0)
    obs, option = torch.randn(32, 4), torch.randn(32, 2)
    q, v = torch.full((32,), 1.0), torch.full((32,), 1.0 - sign * 0.5)
    adv = losses.advantage(q, v, adv_bonus=0.1 * sign)
    before = net(obs, option).detach()
    loss = losses.termination_loss(net(obs, option), adv)
    loss.backward()
    with torch.no_grad():
        for p in net.parameters():
            p -= 0.05 * p.grad
    after = net(obs, option).detach()
    assert bool((sign * (after - before) < 0).all())


def test_fixed_beta_never_updates_the_termination_network():
    config = TsacConfig(obs_dim=4, hidden=(16, 16), batch_size=8, buffer_size=64, critic_warmup=0, actor_warmup=0,
                        termination_warmup=0, fixed_beta=0.5, mc_samples=5)
    learner = TsacLearner(config, seed=0)
    learner.add_batch(_random_batch())
    before = [p.clone() for p in learner.termination.parameters()]
    critic_before = [p.clone() for p in learner.critic.parameters()]
    for _ in range(5):
        metrics = learner.update()
    assert metrics.beta_mean == pytest.approx(0.5)
    assert all(torch.equal(a, b) for a, b in zip(before, learner.termination.parameters()))
    assert not all(torch.equal(a, b) for a, b in zip(critic_before, learner.critic.parameters()))


def test_a_delayed_termination_steps_every_kth_update_and_resumes_on_its_cadence(tmp_path):
    config = TsacConfig(obs_dim=4, hidden=(16, 16), batch_size=8, buffer_size=64, critic_warmup=0, actor_warmup=0,
                        termination_warmup=0, mc_samples=5, termination_every=3, precision=Precision.FLOAT32)
    batch = _random_batch()
    learner = TsacLearner(config, seed=0)
    learner.add_batch(batch)
    stepped = []
    for _ in range(7):
        before = [p.clone() for p in learner.termination.parameters()]
        critic_before = learner.critic.weights[0].clone()
        learner.update_async()
        stepped.append(not all(torch.equal(a, b) for a, b in zip(before, learner.termination.parameters())))
        assert not torch.equal(critic_before, learner.critic.weights[0])  # the critic learns every update
    assert stepped == [True, False, False, True, False, False, True]
    updates, sums, counts = learner.drain_metrics()
    assert updates == 7 and counts["termination_loss"] == 3 and counts["critic_loss"] == 7
    # The cadence counts the learner's updates, which a checkpoint keeps: 4 + 3 resumed == 7.
    first = TsacLearner(config, seed=0)
    first.add_batch(batch)
    for _ in range(4):
        first.update_async()
    first.save(tmp_path / "ckpt")
    resumed = TsacLearner.load(tmp_path / "ckpt")
    for _ in range(3):
        resumed.update_async()
    for a, b in zip(learner.termination.parameters(), resumed.termination.parameters()):
        assert torch.equal(a, b)
    with pytest.raises(ValueError, match="termination_every"):
        TsacConfig(termination_every=0)


def test_learned_beta_is_updated_and_bfloat16_matches_float32_closely():
    config = TsacConfig(obs_dim=4, hidden=(32, 32), batch_size=16, buffer_size=64, critic_warmup=0, actor_warmup=0,
                        termination_warmup=0, mc_samples=10, precision=Precision.FLOAT32)
    results = {}
    for precision in (Precision.FLOAT32, Precision.BFLOAT16):
        learner = TsacLearner(replace(config, precision=precision), seed=0)
        learner.add_batch(_random_batch())
        before = [p.clone() for p in learner.termination.parameters()]
        results[precision] = learner.update()
        assert not all(torch.equal(a, b) for a, b in zip(before, learner.termination.parameters()))
    assert torch.get_float32_matmul_precision() == "highest"  # restored after the update
    a, b = results[Precision.FLOAT32], results[Precision.BFLOAT16]
    assert b.critic_loss == pytest.approx(a.critic_loss, rel=0.05)
    assert b.q_mean == pytest.approx(a.q_mean, rel=0.05, abs=1e-3)


def test_mc_value_with_beta_zero_and_one():
    q_kept = torch.tensor([1.0, 2.0])
    keep_all = torch.ones(2, 3, dtype=torch.bool)
    empty = torch.zeros(0)
    assert losses.mc_value(q_kept, keep_all, empty, empty, 0.4).tolist() == [1.0, 2.0]
    none = torch.zeros(2, 3, dtype=torch.bool)
    fresh = torch.tensor([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    logp = torch.ones(6)
    assert losses.mc_value(q_kept, none, fresh, logp, 0.5).tolist() == pytest.approx([1.5, 4.5])


def test_the_state_values_target_loss_and_advantage_by_hand():
    """TerminationValue.NETWORK: V_xi(s') replaces the mean over fresh options in A, and is
    regressed onto min Q'(s', w') of the critic target's one fresh option. The tiny value
    network is set to V(s) = 3 s + 1."""
    learner = tiny_learner(termination_value=TerminationValue.NETWORK, value_hidden=(1,))
    with torch.no_grad():
        learner.value.net.weights[0].fill_(3.0)
        learner.value.net.biases[0].fill_(1.0)
        learner.value.net.weights[1].fill_(1.0)
        learner.value.net.biases[1].fill_(0.0)
    keep = torch.tensor([True, False])
    # Only the critic target's B fresh options are drawn: no B x M Monte Carlo rows.
    targets = learner.targets(BATCH, noise=torch.zeros(2, 1), keep=keep)
    s2, w = (0.3, 0.5), (0.1, -0.2)
    v = [3 * a + 1 for a in s2]
    q_kept = [q1(a, b) for a, b in zip(s2, w)]
    q_new = [q1(a, MEAN_OPTION) for a in s2]
    assert targets.v_next.tolist() == pytest.approx(v, abs=1e-6)
    assert targets.q_fresh.tolist() == pytest.approx(q_new, abs=1e-6)
    adv = [min(max(q_kept[0] - v[0] + 0.1, -0.5), 0.5), min(max(q_new[1] - v[1] + 0.1, -0.5), 0.5)]
    assert targets.advantage.tolist() == pytest.approx(adv, abs=1e-6)
    # The critic target is the code form's, whatever estimates the advantage's V.
    mc = tiny_learner().targets(BATCH, noise=torch.zeros(2 + 2 * 4, 1), keep=keep)
    assert torch.equal(targets.y, mc.y)
    # J_V = 1/2 mean (V - min Q'(s', w'))^2; its gradient on the output bias is mean(V - target).
    v_pred = learner.value(BATCH.next_obs)
    loss = losses.value_loss(v_pred, targets.q_fresh)
    assert float(loss.detach()) == pytest.approx(0.5 * sum((a - b) ** 2 for a, b in zip(v, q_new)) / 2, abs=1e-6)
    loss.backward()
    assert float(learner.value.net.biases[1].grad) == pytest.approx(sum(a - b for a, b in zip(v, q_new)) / 2, abs=1e-6)


def test_the_state_value_is_learned_in_the_critics_step_and_tracks_the_monte_carlo_value():
    """Every update steps V_xi toward min Q'(s', w'); after a few hundred updates on fixed
    critics it is close to the Monte Carlo mean over fresh options it stands in for."""
    config = TsacConfig(hidden=(32, 32), batch_size=64, buffer_size=256, critic_warmup=0, actor_warmup=0,
                        termination_warmup=0, precision=Precision.FLOAT32, critic_lr=0.0, actor_lr=0.0, value_lr=3e-3,
                        termination_value=TerminationValue.NETWORK)
    learner = TsacLearner(config, seed=0)
    assert len(learner.critic_opt.param_groups) == 2  # the critics and the state value: one Adam step
    g = torch.Generator().manual_seed(1)
    n = 256
    learner.add_batch(Batch.one_step(torch.randn(n, 20, generator=g), torch.rand(n, 2, generator=g) + 0.61,
                                     torch.rand(n, 2, generator=g) * 0.4 + 0.7, torch.randn(n, generator=g),
                                     torch.randn(n, 20, generator=g), torch.zeros(n)))
    s2 = learner.buffer.sample(256, torch.Generator().manual_seed(2)).next_obs

    def error() -> float:
        with torch.no_grad():
            mean, log_std = learner.actor.distribution(s2)
            noise = torch.randn((256 * 200, 2), generator=torch.Generator().manual_seed(3))
            w, _ = learner.actor.squash(mean.repeat_interleave(200, 0), log_std.repeat_interleave(200, 0), noise)
            q = learner.critic_target(s2.repeat_interleave(200, 0), w).min(dim=0).values.view(256, 200).mean(1)
            return float((learner.value(s2) - q).abs().mean() / q.abs().mean())

    before = error()
    metrics = [learner.update() for _ in range(400)]
    assert all(math.isfinite(m.value_loss) for m in metrics) and metrics[-1].value_loss < metrics[0].value_loss
    assert error() < 0.1 < before


def test_the_thesis_50_sample_path_is_unchanged_by_the_state_value():
    """The Monte Carlo learner has no state value and computes what it did before the state
    value existed: these numbers are the commit before's (float32; its weights' sha256 after
    the five updates matched bit for bit on the 2-core EPYC that wrote them)."""
    config = TsacConfig(hidden=(32, 32), batch_size=32, buffer_size=500, critic_warmup=0, actor_warmup=0,
                        termination_warmup=0, mc_samples=50, precision=Precision.FLOAT32,
                        termination_value=TerminationValue.MONTE_CARLO)
    learner = TsacLearner(config, seed=3)
    assert learner.value is None and len(learner.critic_opt.param_groups) == 1
    g = torch.Generator().manual_seed(3)
    n = 200
    learner.add_batch(Batch.one_step(torch.randn(n, 20, generator=g), torch.rand(n, 2, generator=g) * 0.5 + 0.7,
                                     torch.rand(n, 2, generator=g) * 0.5 + 0.7, torch.randn(n, generator=g),
                                     torch.randn(n, 20, generator=g), torch.zeros(n)))
    metrics = [learner.update() for _ in range(5)][-1]
    before = [1.3346316814422607, 0.6228199601173401, 0.3032042980194092, 0.00444767763838172, 0.3999803364276886,
              -1.2419592142105103, 0.05133798345923424, -0.09283922612667084, 0.08697427809238434]
    assert list(metrics[:9]) == pytest.approx(before, rel=1e-5, abs=1e-7)
    assert math.isnan(metrics.value_loss)
    with torch.no_grad():
        assert float(sum(p.double().sum() for p in learner.critic.parameters())) == pytest.approx(-10.557399450102821, rel=1e-6)
        assert float(sum(p.double().sum() for p in learner.termination.parameters())) == pytest.approx(-4.0453958843354485, rel=1e-6)


def test_a_state_value_needs_the_code_form():
    for value in (TerminationValue.NETWORK, TerminationValue.ANTITHETIC):
        with pytest.raises(ValueError, match="code form"):
            TsacConfig(form=TsacForm.LITERAL, termination_value=value)
    assert TsacConfig(form=TsacForm.LITERAL, termination_value=TerminationValue.MONTE_CARLO).mc_samples == 50
    # Nothing to estimate with a fixed termination: no state value is built.
    assert TsacLearner(TsacConfig(fixed_beta=0.5, termination_value=TerminationValue.NETWORK)).value is None


def test_the_antithetic_pairs_value_and_advantage_by_hand():
    """TerminationValue.ANTITHETIC: V(s') = (Q'(s', f(e)) + Q'(s', f(-e))) / 2 with f(e) the
    critic target's own fresh option; no noise beyond its B rows is drawn."""
    learner = tiny_learner(termination_value=TerminationValue.ANTITHETIC)
    keep = torch.tensor([True, False])
    noise = torch.tensor([[0.7], [-1.2]])
    targets = learner.targets(BATCH, noise=noise, keep=keep)
    s2, w = (0.3, 0.5), (0.1, -0.2)
    sigma = math.exp(LOG_STD)
    fresh = [math.tanh(0.5 + sigma * e) for e in (0.7, -1.2)]
    mirror = [math.tanh(0.5 - sigma * e) for e in (0.7, -1.2)]
    v = [(q1(a, f) + q1(a, g)) / 2 for a, f, g in zip(s2, fresh, mirror)]
    assert targets.v_next.tolist() == pytest.approx(v, abs=1e-5)
    # Kept: Q'(s', w) - V + v. Ended: the fresh option judged against its pair, (Q'(f) - Q'(g)) / 2 + v.
    adv = [q1(s2[0], w[0]) - v[0] + 0.1, (q1(s2[1], fresh[1]) - q1(s2[1], mirror[1])) / 2 + 0.1]
    assert targets.advantage.tolist() == pytest.approx([max(min(a, 0.5), -0.5) for a in adv], abs=1e-5)
    # The critic target is the code form's, whatever estimates the advantage's V.
    mc = tiny_learner().targets(BATCH, noise=torch.cat([noise, torch.zeros(2 * 4, 1)]), keep=keep)
    assert torch.equal(targets.y, mc.y)
    assert learner.value is None  # nothing learned for it


def test_the_antithetic_learner_draws_only_the_critic_targets_noise():
    """One (B, d) normal draw for the fresh options and B uniforms for the keep decisions,
    as with a fixed termination's target plus its keeps: no B x M Monte Carlo draw."""
    learner = tiny_learner(termination_value=TerminationValue.ANTITHETIC)
    replica = torch.Generator().set_state(learner.generator.get_state())
    targets = learner.targets(BATCH)
    torch.randn((2, 1), generator=replica)
    torch.rand(2, generator=replica)
    assert torch.equal(learner.generator.get_state(), replica.get_state())
    assert targets.advantage is not None and bool(torch.isfinite(targets.advantage).all())
