"""The TSAC learner (thesis Algorithm 1): twin option critics with Polyak targets, a
squashed-Gaussian option actor, a termination network and a tuned temperature.

One `update()` is one gradient step of Algorithm 1 — critics, actor, alpha, termination,
targets — on a minibatch from the replay buffer, in the config's `TsacForm` (the thesis
code's, or the literal equations); the math is `agents.tsac.losses`. What makes it fast on
this CPU (DESIGN.md: overhead, not arithmetic, dominates):
  * the twin critics are one stacked module (one batched matmul per layer for both);
  * every critic row a target needs goes through the target critics in one forward pass:
    the code form's (s', w), (s', w') and the termination's B x M fresh options; in the
    literal form only the fresh options of the Monte Carlo V(s') (a kept option's value is
    Q(s', w), computed once per row, `losses.mc_value`);
  * with `TerminationValue.ANTITHETIC` the termination's V(s') is the mean of the critic
    target's fresh option and its mirror: B rows more in that pass instead of B x M; with
    `TerminationValue.NETWORK` a learned state value, regressed onto the fresh option's value
    the critic target computes anyway (one small MLP's forward and backward, in the critics'
    Adam step);
  * targets, V and the advantage are computed under `no_grad`, the actor's loss runs
    through detached critic weights (no graph into the critics), fused Adam, one foreach
    lerp for the Polyak update;
  * no host sync: the step's metrics stay on the device, summed there until
    `drain_metrics`; on CUDA, once the warm-ups are over, the whole step (minibatch draw,
    targets, three losses, two Adam steps, Polyak) is captured in a CUDA graph and replayed
    (`update_async`), so a step costs one graph launch from Python.
"""

from __future__ import annotations

import copy
import warnings
from contextlib import contextmanager
from pathlib import Path
from typing import NamedTuple

import numpy as np
import torch

from agents.algorithms import checkpoint_kind
from checkpoints.config_json import from_json, to_json
from agents.rl.networks import SquashedGaussianActor, StateValueNet, TerminationNet, TwinCritic, twin_forward
from agents.rl.optim import adam, polyak
from checkpoints.optimizer_state import load_optimizer_state, optimizer_state
from agents.rl.replay import Batch, ReplayBuffer
from checkpoints.files import CheckpointError, atomic_write_json, expect_tensors, load_tensors, read_json, save_tensors
from agents.tsac import losses
from agents.tsac.config import EntropyBonus, PolicyPrior, Precision, TerminalValue, TerminationValue, TsacConfig, TsacForm


class TsacMetrics(NamedTuple):
    critic_loss: float
    actor_loss: float
    alpha_loss: float
    termination_loss: float
    alpha: float
    entropy: float
    """-E[log pi(w~|s)] of the actor's fresh samples on the batch."""
    beta_mean: float
    """Mean beta(s', w) on the batch."""
    q_mean: float
    advantage_mean: float
    value_loss: float
    """The state value's regression loss (`TerminationValue.NETWORK`; NaN otherwise)."""
    prior_kl: float
    """Mean KL(pi(.|s) || prior) on the batch (`PolicyPrior.ZERO_OFFSET`; NaN otherwise)."""


class Targets(NamedTuple):
    y: torch.Tensor
    """The critic target (B,)."""
    beta_next: torch.Tensor
    v_next: torch.Tensor
    """V(s') of the target critics: the Monte Carlo mean over pi_Omega with the entropy
    bonus where `EntropyBonus.NEXT` (literal form); the mean over fresh options without it
    (code form, when the advantage is computed), else the one fresh option's soft value."""
    advantage: torch.Tensor | None
    """The termination's advantage (None when the termination is not learned)."""
    option_judged: torch.Tensor
    """The option (B, d) at which A and the termination loss's beta are taken: w (literal
    form), or w~ ~ pi_Omega(.|s', w) (code form)."""
    q_fresh: torch.Tensor | None = None
    """min_j Q'_j(s', w') of the code form's one fresh option (B,): the state value's
    regression target."""
    keep: torch.Tensor | None = None
    """(B,) bool: where w~ keeps w (code form, when the advantage is computed)."""


class TsacLearner:
    """Networks, optimisers, temperature, replay buffer and the update. `seed` makes it
    reproducible: initial weights, replay sampling and the update's noise."""

    def __init__(self, config: TsacConfig | None = None, seed: int = 0, kind: str = "tsac",
                 device: torch.device | str = "cpu") -> None:
        self.config = cfg = config or TsacConfig()
        self.kind = kind
        """The checkpoint kind ('tsac', or 'sac' for flat SAC through the same update)."""
        self.device = dev = torch.device(device)
        """Where networks, optimiser state and replay live (`agents.rl.runtime.resolve_device`)."""
        torch.manual_seed(seed)  # the initial weights, drawn on the CPU: the same on every device
        self.actor = SquashedGaussianActor(cfg.obs_dim, cfg.option_low, cfg.option_high, cfg.hidden).to(dev)
        self.prior_std = torch.tensor(cfg.prior_std_per_entry, dtype=torch.float32, device=dev)
        """The zero-offset prior's standard deviation per option entry (`TsacConfig.prior_std`)."""
        self.critic = TwinCritic(cfg.obs_dim, cfg.option_dim, cfg.hidden).to(dev)
        self.critic_target = copy.deepcopy(self.critic).requires_grad_(False)
        self.termination = TerminationNet(cfg.obs_dim, cfg.option_dim, cfg.hidden, cfg.termination_bias_init).to(dev)
        # Drawn after the others, so they start as they always did.
        self.value = (StateValueNet(cfg.obs_dim, cfg.value_hidden).to(dev) if self.learns_state_value(cfg) else None)
        """V_xi(s) of the termination's advantage (`TerminationValue.NETWORK`), else None."""
        self.log_alpha = torch.nn.Parameter(torch.tensor(float(np.log(cfg.initial_alpha)), device=dev))
        on_cuda = dev.type == "cuda"
        value_group = [] if self.value is None else [{"params": self.value.parameters(), "lr": cfg.value_lr}]
        self.critic_opt = adam([{"params": self.critic.parameters(), "lr": cfg.critic_lr}, *value_group],
                               capturable=on_cuda)
        self.policy_opt = adam([
            {"params": self.actor.parameters(), "lr": cfg.actor_lr},
            {"params": [self.log_alpha], "lr": cfg.alpha_lr},
            {"params": self.termination.parameters(), "lr": cfg.termination_lr},
        ], capturable=on_cuda)
        self.buffer = ReplayBuffer(cfg.buffer_size, cfg.obs_dim, cfg.option_dim, dev)
        self.generator = torch.Generator(device=dev).manual_seed(seed + 1)
        self.steps_seen = 0
        """Transitions added so far (drives the warm-ups and the update-to-data ratio)."""
        self.updates = 0
        self._update_credit = 0.0
        self.demos: ReplayBuffer | None = None
        """Demonstrations (`add_demos`), kept apart from the replay buffer; not checkpointed
        (the trainer collects them again, deterministically, on resume)."""
        self.demo_fraction = 0.0
        self.cuda_graph = on_cuda and cfg.form is TsacForm.CODE
        """Capture the update in a CUDA graph once the warm-ups are over (CUDA, the code
        form: the literal form's Monte Carlo draw has a data-dependent shape)."""
        self._graphs: dict[bool, tuple[torch.cuda.CUDAGraph, torch.Tensor]] = {}
        """The captured step and its metrics, per whether it steps the termination (two
        shapes where `termination_every` > 1)."""
        self._graph_warmups: dict[bool, int] = {}
        self._capturing = False
        self._metric_sums = torch.zeros(len(TsacMetrics._fields), dtype=torch.float64, device=dev)
        self._metric_counts = torch.zeros(len(TsacMetrics._fields), dtype=torch.int64, device=dev)
        self._undrained = 0

    @staticmethod
    def learns_state_value(config: TsacConfig) -> bool:
        """A learned termination whose advantage takes V(s') from a state-value network."""
        return config.fixed_beta is None and config.termination_value is TerminationValue.NETWORK

    # ------------------------------------------------------------------ data
    def add(self, obs, option_prev, option, reward: float, next_obs, done: bool, option_boot=None,
            steps: float = 1.0) -> None:
        """One transition (a 1-step one, or an n-step row of `agents.rl.nstep.NStep`)."""
        self.buffer.add(obs, option_prev, option, reward, next_obs, done, option_boot, steps)
        self.steps_seen += 1
        self._update_credit += self.config.updates_per_step

    def add_batch(self, batch: Batch) -> None:
        self.buffer.add_many(batch)
        self.steps_seen += batch.obs.shape[0]
        self._update_credit += self.config.updates_per_step * batch.obs.shape[0]

    def add_demos(self, batch: Batch, fraction: float) -> None:
        """Keep `batch` (demonstrations, `agents.tsac.demos`) apart and draw `fraction` of
        every minibatch from it from now on."""
        if not 0.0 < fraction < 1.0:
            raise ValueError(f"demo fraction must be in (0, 1), got {fraction}")
        self.demos = ReplayBuffer(batch.obs.shape[0], self.config.obs_dim, self.config.option_dim, self.device)
        self.demos.add_many(batch)
        self.demo_fraction = fraction
        self._graphs, self._graph_warmups = {}, {}  # the minibatch's make-up changed: capture anew

    def behaviour_clone(self, updates: int) -> tuple[float, float]:
        """A behaviour-cloning start: `updates` Adam steps of the actor's mean option toward
        the demonstrations' (`losses.bc_loss`) on minibatches of the demo buffer; returns the
        loss at the first step and at the last. Only the actor moves, with an Adam of its own
        (discarded after), so SAC's optimiser starts from its usual state. The spread is not
        fitted to the demonstrations: matching the demonstrator by likelihood would shrink it,
        and with it the exploration SAC starts from. Under the zero-offset prior it is fitted
        to the prior's (`losses.spread_loss`), so the learner starts at its prior, exploring as
        widely per entry as the prior allows."""
        if self.demos is None:
            raise RuntimeError("behaviour cloning needs demonstrations (add_demos first)")
        if updates <= 0:
            raise ValueError(f"behaviour-cloning updates must be > 0, got {updates}")
        optimiser = adam([{"params": self.actor.parameters(), "lr": self.config.actor_lr}])
        with self._matmul_precision():
            for step in range(updates):
                batch = self.demos.sample(self.config.batch_size, self.generator)
                mean, log_std = self.actor.distribution(batch.obs)
                loss = losses.bc_loss(self.actor.to_box(torch.tanh(mean)), batch.option, self.actor.half_range)
                if self.config.prior is PolicyPrior.ZERO_OFFSET:
                    loss = loss + losses.spread_loss(log_std, self.prior_std)
                optimiser.zero_grad(set_to_none=True)
                loss.backward()
                optimiser.step()
                if step == 0:
                    first = loss.detach()
        return float(first), float(loss.detach())

    def sample_batch(self) -> Batch:
        """A minibatch: from the replay buffer, with its demo share from the demo buffer."""
        cfg = self.config
        n_demo = self._demo_rows()
        own = self.buffer.sample(cfg.batch_size - n_demo, self.generator, graphable=self._capturing)
        if n_demo == 0:
            return own
        demo = self.demos.sample(n_demo, self.generator, graphable=self._capturing)
        return Batch(*(torch.cat([a, b]) for a, b in zip(own, demo)))

    def _demo_rows(self) -> int:
        """Rows of each minibatch drawn from the demonstrations (its last ones)."""
        return round(self.config.batch_size * self.demo_fraction) if self.demos is not None else 0

    def due_updates(self) -> int:
        """Updates owed by the update-to-data ratio (0 during the critic warm-up)."""
        if self.steps_seen < self.config.critic_warmup:
            self._update_credit = 0.0
            return 0
        n = int(self._update_credit)
        self._update_credit -= n
        return n

    @property
    def alpha(self) -> float:
        return float(self.log_alpha.detach().exp())

    # ------------------------------------------------------------------ update
    def update(self) -> TsacMetrics:
        """One gradient step on a minibatch (after the critic warm-up), its metrics as floats
        (a host sync: the trainer and the league call `update_async`)."""
        return TsacMetrics(*self.update_async().tolist())

    def update_async(self) -> torch.Tensor:
        """One gradient step without a host sync. Its metrics — a vector in `TsacMetrics`'
        order on the learner's device, NaN where a loss was not computed — are returned and
        added to the sums `drain_metrics` hands out."""
        with self._matmul_precision():
            if self._graph_due():
                metrics = self._graph_step()
            else:
                metrics = self._update()
        self.updates += 1
        self._undrained += 1
        finite = torch.isfinite(metrics)
        self._metric_sums += torch.where(finite, metrics, 0.0).double()
        self._metric_counts += finite
        return metrics

    def drain_metrics(self) -> tuple[int, dict[str, float], dict[str, int]]:
        """(updates, sums, counts) since the last call: how many updates ran and each
        metric's sum and count over them (NaNs left out); one host sync for any number of
        updates."""
        sums, counts = self._metric_sums.tolist(), self._metric_counts.tolist()
        updates, self._undrained = self._undrained, 0
        self._metric_sums.zero_()
        self._metric_counts.zero_()
        return updates, dict(zip(TsacMetrics._fields, sums)), dict(zip(TsacMetrics._fields, counts))

    @contextmanager
    def _matmul_precision(self):
        if self.config.precision is Precision.FLOAT32:
            yield
            return
        previous = torch.get_float32_matmul_precision()
        torch.set_float32_matmul_precision("medium")  # oneDNN: bfloat16 matmuls on AMX
        try:
            yield
        finally:
            torch.set_float32_matmul_precision(previous)

    # ------------------------------------------------------------------ CUDA graph
    _GRAPH_WARMUPS = 3
    """Eager steps on a side stream before the capture (PyTorch's recipe: lazy state such as
    cuBLAS workspaces and the optimisers' buffers must exist before it)."""

    def _graph_due(self) -> bool:
        """The step's shape is fixed once every warm-up is over: from then on it is graphed."""
        cfg = self.config
        learned_beta = cfg.fixed_beta is None
        return (self.cuda_graph and self.steps_seen >= cfg.actor_warmup
                and (not learned_beta or self.steps_seen >= cfg.termination_warmup))

    def _graph_step(self) -> torch.Tensor:
        key = self._learns_termination()
        if key in self._graphs:
            graph, metrics = self._graphs[key]
            graph.replay()
            return metrics.clone()
        if self._graph_warmups.get(key, 0) < self._GRAPH_WARMUPS:
            side = torch.cuda.Stream(self.device)
            side.wait_stream(torch.cuda.current_stream(self.device))
            with torch.cuda.stream(side):
                metrics = self._update()
            torch.cuda.current_stream(self.device).wait_stream(side)
            self._graph_warmups[key] = self._graph_warmups.get(key, 0) + 1
            return metrics
        graph = torch.cuda.CUDAGraph()
        try:
            if hasattr(graph, "register_generator_state"):
                graph.register_generator_state(self.generator)  # replays advance our generator
            self._capturing = True
            with torch.cuda.graph(graph):
                metrics = self._update()
        except RuntimeError as exc:
            self.cuda_graph = False
            warnings.warn(f"TSAC: CUDA graph capture failed ({exc}); updating eagerly on {self.device}", stacklevel=2)
            return self._update()
        finally:
            self._capturing = False
        self._graphs[key] = (graph, metrics)
        graph.replay()  # the capture recorded the step without running it
        return metrics.clone()

    def _termination_live(self) -> bool:
        """A learned termination past its warm-up."""
        return self.config.fixed_beta is None and self.steps_seen >= self.config.termination_warmup

    def _learns_termination(self) -> bool:
        """Whether this update steps the termination: a live one, on the `termination_every`
        cadence of the updates."""
        return self._termination_live() and self.updates % self.config.termination_every == 0

    def _update(self) -> torch.Tensor:
        cfg = self.config
        batch = self.sample_batch()
        learn_actor = self.steps_seen >= cfg.actor_warmup
        learn_termination = self._learns_termination()
        literal = cfg.form is TsacForm.LITERAL
        # beta(s', w) once: its value serves the target and its graph the termination loss
        # (the literal form's at w; the code form's at w~, which is w on most rows: `_beta_judged`).
        if learn_termination and (literal or not self.cuda_graph):
            beta_next = self.termination(batch.next_obs, batch.option_boot)
        else:
            with torch.no_grad():
                beta_next = self.beta(batch.next_obs, batch.option_boot)
        nan = torch.full((), float("nan"), device=self.device)
        v_pred = None if self.value is None else self.value(batch.next_obs)
        targets = self.targets(batch, beta_next.detach(), with_advantage=learn_termination,
                               v_next=None if v_pred is None else v_pred.detach())
        q_pred = self.critic(batch.obs, batch.option)
        critic_loss = losses.critic_loss(q_pred, targets.y)
        value_loss = nan if v_pred is None else losses.value_loss(v_pred, targets.q_fresh)
        # The state value's parameters are a group of the critics' Adam: one step for both.
        self.critic_opt.zero_grad(set_to_none=True)
        (critic_loss if v_pred is None else critic_loss + value_loss).backward()
        self.critic_opt.step()

        # Actor, temperature and termination have disjoint parameters and losses that do
        # not depend on each other's step: one backward, one fused Adam step (param groups
        # keep their learning rates; a parameter without a gradient is left alone).
        policy_loss = torch.zeros((), device=self.device)
        actor_loss = alpha_loss = termination_loss = policy_loss
        entropy = prior_kl = nan
        if not learn_termination and self._termination_live():
            termination_loss = nan  # a delayed step: the epoch's mean is over the steps that learn it
        if learn_actor:
            # `actor.sample`, with the Gaussian kept for the prior's KL (the same draw).
            mean, log_std = self.actor.distribution(batch.obs)
            noise = torch.randn(mean.shape, generator=self.generator, dtype=mean.dtype, device=self.device)
            option_new, log_prob = self.actor.squash(mean, log_std, noise)
            frozen = [p.detach() for p in self.critic.params()]
            q_new = self.critic(batch.obs, option_new, params=frozen).min(dim=0).values
            if cfg.prior is PolicyPrior.NONE:
                actor_loss = losses.actor_loss(self.log_alpha.exp().detach(), log_prob, q_new)
                alpha_loss = losses.alpha_loss(self.log_alpha, log_prob, cfg.target_entropy)
            else:
                kl = losses.prior_kl(mean, log_std, self.prior_std)
                actor_loss = losses.prior_actor_loss(self.log_alpha.exp().detach(), kl, q_new)
                alpha_loss = losses.prior_alpha_loss(self.log_alpha, kl, cfg.prior_kl_target)
                prior_kl = kl.detach().mean()
            if cfg.bc_weight and self.demos is not None:  # the demo rows close the minibatch
                demo = slice(cfg.batch_size - self._demo_rows(), None)
                bc = losses.bc_loss(self.actor.mode(batch.obs[demo]), batch.option[demo], self.actor.half_range)
                actor_loss = actor_loss + cfg.bc_weight * q_new.detach().abs().mean() * bc
            policy_loss = actor_loss + alpha_loss
            entropy = -log_prob.detach().mean()
        if learn_termination:
            termination_loss = losses.termination_loss(self._beta_judged(batch, beta_next, targets), targets.advantage)
            policy_loss = policy_loss + termination_loss
        if policy_loss.requires_grad:
            self.policy_opt.zero_grad(set_to_none=True)
            policy_loss.backward()
            self.policy_opt.step()

        polyak(self.critic_target.params(), self.critic.params(), cfg.tau)
        return torch.stack([  # TsacMetrics' order
            critic_loss.detach(), actor_loss.detach(), alpha_loss.detach(), termination_loss.detach(),
            self.log_alpha.detach().exp(), entropy, targets.beta_next.mean(), q_pred.detach().mean(),
            targets.advantage.mean() if targets.advantage is not None else nan, value_loss.detach(), prior_kl,
        ]).float()

    def _beta_judged(self, batch: Batch, beta_next: torch.Tensor, targets: Targets) -> torch.Tensor:
        """beta(s', w~) with its graph, for the termination loss. The literal form judges w
        itself. In the code form w~ keeps w where the option goes on (probability 1 - beta,
        ~95 % of rows at the thesis's initial beta), and there beta(s', w~) is the target's
        beta(s', w), computed with its graph: only the rows whose option ended take a forward
        of their own. (A CUDA graph needs fixed shapes: there every row takes it.)"""
        if self.config.form is TsacForm.LITERAL:
            return beta_next
        if self.cuda_graph:
            return self.termination(batch.next_obs, targets.option_judged)
        ended = (~targets.keep).nonzero(as_tuple=True)[0]
        if ended.numel() == 0:
            return beta_next
        beta_ended = self.termination(batch.next_obs[ended], targets.option_judged[ended])
        return beta_next.index_put((ended,), beta_ended)

    @torch.no_grad()
    def targets(self, batch: Batch, beta_next: torch.Tensor | None = None, with_advantage: bool | None = None,
                noise: torch.Tensor | None = None, keep: torch.Tensor | None = None,
                v_next: torch.Tensor | None = None) -> Targets:
        """Critic target y, beta(s', w), V(s') and A for a batch, in the config's `TsacForm`.
        beta(s', w) (B,), the keep decisions `keep` and the fresh options' `noise` may be
        given; else they are computed or drawn (their shapes: `_code_targets`,
        `_literal_targets`). `v_next` (B,): the termination's V(s') from the state value
        (code form), in place of the Monte Carlo mean; with a state value and no `v_next`,
        the state value is evaluated here."""
        if with_advantage is None:
            with_advantage = self.config.fixed_beta is None  # A only serves the termination's loss
        if beta_next is None:
            beta_next = self.beta(batch.next_obs, batch.option_boot)
        if self.config.form is TsacForm.CODE:
            if v_next is None and with_advantage and self.value is not None:
                v_next = self.value(batch.next_obs)
            return self._code_targets(batch, beta_next, with_advantage, noise, keep, v_next)
        return self._literal_targets(batch, beta_next, with_advantage, noise, keep)

    def _discount(self, batch: Batch) -> torch.Tensor | float:
        """gamma ** steps per row; the plain gamma while every row is a 1-step one."""
        return self.config.gamma if self.config.n_step == 1 else torch.pow(self.config.gamma, batch.steps)

    def _terminal_value(self, u_next: torch.Tensor, done: torch.Tensor) -> torch.Tensor | None:
        """V_end of the critic target: None for the thesis's 0 (the target as it always was)."""
        if self.config.terminal_value is TerminalValue.PLAY_ON:
            return losses.play_on_value(u_next, done)
        return None

    def _entropy_current(self, batch: Batch, alpha: torch.Tensor) -> torch.Tensor | None:
        if self.config.entropy_bonus is not EntropyBonus.CURRENT:
            return None
        if self.config.prior is PolicyPrior.ZERO_OFFSET:
            return alpha * losses.prior_kl(*self.actor.distribution(batch.obs), self.prior_std)
        return alpha * self.actor.log_prob(batch.obs, batch.option)

    def _code_targets(self, batch: Batch, beta_next: torch.Tensor, with_advantage: bool,
                      noise: torch.Tensor | None, keep: torch.Tensor | None, v_next: torch.Tensor | None) -> Targets:
        """`TsacForm.CODE`. noise (B + B M, d): rows 0..B-1 draw the critic target's fresh
        w' (which also serves as w~ where the option ends), row B + b M + m the m-th option of
        V(s'_b) (only the B rows with `TerminationValue.ANTITHETIC`, whose V takes w' and its
        mirror, or where `v_next` is given); keep (B,) bool: w~ keeps w. One target-critic
        pass over 2B (+ B M, or + B) rows."""
        cfg = self.config
        alpha = self.log_alpha.exp()
        s2, w = batch.next_obs, batch.option_boot
        n, m = s2.shape[0], cfg.mc_samples
        estimates_v = with_advantage and v_next is None  # the advantage's V is computed here
        monte_carlo = estimates_v and cfg.termination_value is TerminationValue.MONTE_CARLO
        mirror = estimates_v and cfg.termination_value is TerminationValue.ANTITHETIC
        mean2, log_std2 = self.actor.distribution(s2)
        if noise is None:
            noise = torch.randn((n + (n * m if monte_carlo else 0), cfg.option_dim), generator=self.generator,
                                device=self.device)
        w_fresh, log_prob_fresh = self.actor.squash(mean2, log_std2, noise[:n])
        x = [torch.cat([s2, w], dim=1), torch.cat([s2, w_fresh], dim=1)]
        if monte_carlo:
            w_v, _ = self.actor.squash(mean2.repeat_interleave(m, 0), log_std2.repeat_interleave(m, 0), noise[n:])
            x.append(torch.cat([s2.repeat_interleave(m, 0), w_v], dim=1))
        elif mirror:
            x.append(torch.cat([s2, self.actor.squash(mean2, log_std2, -noise[:n])[0]], dim=1))
        q = twin_forward(torch.cat(x), self.critic_target.params(), 2).min(dim=0).values
        q_kept, q_new = q[:n], q[n : 2 * n]
        if cfg.entropy_bonus is not EntropyBonus.NEXT:
            entropy_new = torch.zeros(n, device=self.device)
        elif cfg.prior is PolicyPrior.ZERO_OFFSET:  # the soft value's KL, exact at s' (no sample's noise)
            entropy_new = alpha * losses.prior_kl(mean2, log_std2, self.prior_std)
        else:
            entropy_new = alpha * log_prob_fresh
        # (1 - beta') Q'(s', w) + beta' Q'(s', w') - alpha log pi(w'|s') (or alpha KL(s')): the
        # entropy term is not weighted by beta' (thesis code).
        u_next = losses.value_on_arrival(beta_next, q_kept, q_new) - entropy_new
        y = losses.critic_target(batch.reward, batch.done, self._discount(batch), u_next,
                                  self._entropy_current(batch, alpha), self._terminal_value(u_next, batch.done))
        if not with_advantage:
            return Targets(y, beta_next, q_new - entropy_new, None, w, q_new)
        if keep is None:
            keep = torch.rand(n, generator=self.generator, device=self.device) >= beta_next
        judged = torch.where(keep.unsqueeze(1), w, w_fresh)
        if monte_carlo:
            v_fresh = q[2 * n :].view(n, m).mean(dim=1)
        elif mirror:
            v_fresh = 0.5 * (q_new + q[2 * n :])
        else:
            v_fresh = v_next
        adv = losses.clipped_advantage(torch.where(keep, q_kept, q_new), v_fresh, cfg.adv_bonus, cfg.adv_clip)
        return Targets(y, beta_next, v_fresh, adv, judged, q_new, keep)

    def _literal_targets(self, batch: Batch, beta_next: torch.Tensor, with_advantage: bool,
                         noise: torch.Tensor | None, keep: torch.Tensor | None) -> Targets:
        """`TsacForm.LITERAL`. keep (B, M) bool: the m-th option of V(s'_b) keeps w; noise
        (K, d) draws the K = (~keep).sum() fresh ones (row-major)."""
        cfg = self.config
        alpha = self.log_alpha.exp()
        s2, w = batch.next_obs, batch.option_boot
        n = s2.shape[0]
        if keep is None:
            keep = torch.rand((n, cfg.mc_samples), generator=self.generator, device=self.device) >= beta_next.unsqueeze(1)
        mean2, log_std2 = self.actor.distribution(s2)
        rows = (~keep).nonzero(as_tuple=True)[0]
        mean2, log_std2, s2_fresh = mean2[rows], log_std2[rows], s2[rows]
        if noise is None:
            noise = torch.randn((s2_fresh.shape[0], cfg.option_dim), generator=self.generator, device=self.device)
        w_fresh, log_prob_fresh = self.actor.squash(mean2, log_std2, noise)
        x = torch.cat([torch.cat([s2, w], dim=1), torch.cat([s2_fresh, w_fresh], dim=1)])
        q_target = twin_forward(x, self.critic_target.params(), 2).min(dim=0).values
        entropy_alpha = alpha if cfg.entropy_bonus is EntropyBonus.NEXT else 0.0
        v_next = losses.mc_value(q_target[:n], keep, q_target[n:], log_prob_fresh, entropy_alpha)
        u_next = losses.value_on_arrival(beta_next, q_target[:n], v_next)
        y = losses.critic_target(batch.reward, batch.done, self._discount(batch), u_next,
                                  self._entropy_current(batch, alpha), self._terminal_value(u_next, batch.done))
        adv = None
        if with_advantage:
            q_online = twin_forward(x, self.critic.params(), 2).min(dim=0).values
            v_online = losses.mc_value(q_online[:n], keep, q_online[n:], log_prob_fresh, 0.0)
            adv = losses.advantage(q_online[:n], v_online, cfg.adv_bonus)
        return Targets(y, beta_next, v_next, adv, w)

    def beta(self, obs: torch.Tensor, option: torch.Tensor) -> torch.Tensor:
        if self.config.fixed_beta is not None:
            return torch.full((obs.shape[0],), self.config.fixed_beta, device=obs.device)
        return self.termination(obs, option)

    # ------------------------------------------------------------------ checkpoints
    def _modules(self) -> dict[str, torch.nn.Module]:
        modules = {"actor": self.actor, "critic": self.critic, "critic_target": self.critic_target,
                   "termination": self.termination}
        return modules if self.value is None else modules | {"value": self.value}

    def _optimizers(self) -> dict[str, torch.optim.Optimizer]:
        return {"critic_opt": self.critic_opt, "policy_opt": self.policy_opt}

    def policy_tensors(self) -> dict[str, torch.Tensor]:
        """What acting needs: the actor and the termination network, on the CPU (a copy
        where the learner is on an accelerator: how weights are published)."""
        out = {f"actor.{k}": v.cpu() for k, v in self.actor.state_dict().items()}
        out.update({f"termination.{k}": v.cpu() for k, v in self.termination.state_dict().items()})
        return out

    def restore_policy(self, tensors: dict[str, torch.Tensor]) -> None:
        """Put a policy back (`policy_tensors()` of an earlier step: the actor and the
        termination) and reset their Adam moments, which point the way the policy left; the
        critics, their optimiser, the temperature and the replay buffer keep what they
        learned since (`league.guard`'s rollback)."""
        from agents.tsac.policy import load_policy_tensors

        load_policy_tensors(Path("restored policy"), tensors, self.actor, self.termination)
        for param in (*self.actor.parameters(), *self.termination.parameters()):
            self.policy_opt.state.pop(param, None)
        self._graphs, self._graph_warmups = {}, {}  # captured steps hold the old moments

    def save(self, folder: Path, with_buffer: bool = True) -> dict:
        """Write everything needed to resume exactly into `folder` (files written atomically;
        the caller makes the folder itself appear atomically). Returns the state JSON."""
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        tensors: dict[str, torch.Tensor] = {}
        for name, module in self._modules().items():
            tensors.update({f"{name}.{k}": v for k, v in module.state_dict().items()})
        tensors["log_alpha"] = self.log_alpha.detach().clone()
        tensors["rng.update"] = self.generator.get_state()
        optim_meta = {}
        for name, opt in self._optimizers().items():
            t, meta = optimizer_state(name, opt)
            tensors.update(t)
            optim_meta[name] = meta
        state = {
            "kind": self.kind,
            "config": config_to_json(self.config),
            "steps_seen": self.steps_seen,
            "updates": self.updates,
            "update_credit": self._update_credit,
            "optimizers": optim_meta,
            "weights": {"file": "learner.safetensors", "sha256": save_tensors(folder / "learner.safetensors", tensors)},
            "policy": {"file": "policy.safetensors", "sha256": save_tensors(folder / "policy.safetensors", self.policy_tensors())},
        }
        if with_buffer:
            state["replay"] = self.buffer.save(folder / "replay.safetensors")
        atomic_write_json(folder / "learner.json", state)
        return state

    @classmethod
    def load(cls, folder: Path, device: torch.device | str = "cpu") -> TsacLearner:
        folder = Path(folder)
        state = read_json(folder / "learner.json")
        kind = checkpoint_kind(state)
        if kind not in ("tsac", "sac"):
            raise CheckpointError(f"{folder / 'learner.json'} is not a TSAC or flat-SAC learner checkpoint (kind {kind!r})")
        learner = cls(config_from_json(state["config"]), kind=kind, device=device)
        path = folder / state["weights"]["file"]
        tensors = load_tensors(path, state["weights"]["sha256"])
        for name, module in learner._modules().items():
            own = module.state_dict()
            expect_tensors(path, tensors, {f"{name}.{k}": tuple(v.shape) for k, v in own.items()})
            module.load_state_dict({k: tensors[f"{name}.{k}"] for k in own})
        expect_tensors(path, tensors, {"log_alpha": ()})
        with torch.no_grad():
            learner.log_alpha.copy_(tensors["log_alpha"])
        rng = tensors.get("rng.update")
        if rng is None:
            raise CheckpointError(f"checkpoint file {path} lacks the tensor 'rng.update'")
        if rng.shape == learner.generator.get_state().shape:  # else resumed on another device kind: a fresh stream
            learner.generator.set_state(rng)
        for name, opt in learner._optimizers().items():
            try:
                load_optimizer_state(name, opt, tensors, state["optimizers"][name], source=str(path))
            except (KeyError, ValueError) as exc:
                raise CheckpointError(f"checkpoint file {path}: optimiser {name} does not load ({exc})") from None
        learner.steps_seen = int(state["steps_seen"])
        learner.updates = int(state["updates"])
        learner._update_credit = float(state["update_credit"])
        if "replay" in state:
            learner.buffer.load(folder / state["replay"]["file"], state["replay"])
        return learner


#: What a checkpoint written before a field existed meant by its absence.
LEGACY_FIELDS = {"form": TsacForm.LITERAL.value, "precision": Precision.FLOAT32.value,
                 "termination_value": TerminationValue.MONTE_CARLO.value}


def config_to_json(config: TsacConfig) -> dict:
    return to_json(config)


def config_from_json(obj: dict) -> TsacConfig:
    try:
        return from_json(TsacConfig, obj, missing=LEGACY_FIELDS)
    except (TypeError, ValueError) as exc:
        raise CheckpointError(f"checkpoint holds an invalid TsacConfig ({exc})") from None
