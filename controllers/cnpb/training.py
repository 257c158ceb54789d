"""One CNP-B training step, and what a plan is judged by (thesis §3.2.1, §4.2.1).

`CnpbLearner` holds the network, Adam, the loss weights α and the bank of table points; each
`step()` draws a minibatch of planning problems (Table 3.3's strategy: fixed pairs, or bank
points paired afresh), plans them, takes the weighted constraint loss's gradient step and
raises the α of the terms still above threshold. `judge()` is the evaluation: the share of
plans that break an env constraint anywhere (`violation_rate`), each term, the durations.
State goes to and from flat tensors + JSON (`state_tensors`, `load_state`) for safetensors
checkpoints; the run folder around it is `league.cnpb`.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field

import numpy as np
import torch

from checkpoints.optimizer_state import load_optimizer_state, optimizer_state
from controllers.cnpb.bspline import SplineBasis
from controllers.cnpb.dataset import DatasetConfig, Pairs, PointBank, Strategy, build_bank, cat_pairs, draw_pairs, take
from controllers.cnpb.losses import LOSS_TERMS, ConstraintLosses, LossConfig, LossWeights
from controllers.cnpb.network import CnpbNetwork, PlannerConfig, plan


@dataclass(frozen=True)
class CnpbTrainConfig:
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    losses: LossConfig = field(default_factory=LossConfig)
    dataset: DatasetConfig = field(default_factory=DatasetConfig)
    strategy: Strategy = Strategy.PRETRAINED
    fixed_pairs: int = 20_000
    """Problems drawn once for `Strategy.FIXED` (thesis: 100,000)."""
    steps: int = 3000
    batch_size: int = 128
    lr: float = 3e-4
    seed: int = 0
    pretrained_refresh: int = 200
    """Strategies 3 and 4 without a given planner: the mid-motion starts come from a frozen
    copy of the network being trained, refreshed every this many steps."""
    arrival_fraction: float = 0.25
    """Strategies 3 and 4: the share of mid-motion starts taken at the end of a plan that
    arrives moving, with that plan's own goal at rest as the new goal — the stop after a hit
    that the controller plans whenever a plan ends moving."""
    failure_fraction: float = 0.25
    """Strategy 4: the share of each minibatch drawn from the failure set (once it has any)."""
    failure_capacity: int = 20_000
    """Strategy 4: the failure set keeps the latest this many failed problems."""
    jitter_phases: bool = True
    """Sample each step's plans at fresh stratified random phases (`SplineBasis.jittered`)
    instead of the fixed uniform grid."""

    def __post_init__(self) -> None:
        for name in ("fixed_pairs", "steps", "batch_size", "failure_capacity"):
            if getattr(self, name) <= 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")
        if not self.lr > 0:
            raise ValueError(f"lr must be > 0, got {self.lr}")
        for name in ("arrival_fraction", "failure_fraction"):
            if not 0 <= getattr(self, name) <= 1:
                raise ValueError(f"{name} must be in [0, 1], got {getattr(self, name)}")


class CnpbLearner:
    def __init__(self, config: CnpbTrainConfig, bank: PointBank | None = None,
                 pretrained: CnpbNetwork | None = None) -> None:
        self.config = config
        torch.manual_seed(config.seed)
        self.network = CnpbNetwork(config.planner)
        self.basis = SplineBasis(config.planner.spline)
        self.losses = ConstraintLosses(config.losses)
        self.weights = LossWeights(config.losses)
        self.optimizer = torch.optim.Adam(self.network.parameters(), lr=config.lr)
        self.bank = bank if bank is not None else build_bank(config.dataset)
        self.rng = np.random.default_rng(config.seed)
        self.steps = 0
        self.fixed = draw_pairs(self.bank, config.fixed_pairs, np.random.default_rng(config.seed + 1)) \
            if config.strategy is Strategy.FIXED else None
        self.pretrained = pretrained
        """Where strategies 3-4's mid-motion starts come from (None: a refreshed frozen copy)."""
        self._given_pretrained = pretrained is not None
        self.failures: Pairs | None = None
        """Strategy 4's failure set: the latest `failure_capacity` problems whose plans broke a constraint."""

    def _draw(self, n: int) -> Pairs:
        return draw_pairs(self.bank, n, self.rng, self.config.dataset.rest_goal_fraction)

    def minibatch(self) -> Pairs:
        n = self.config.batch_size
        if self.fixed is not None:
            return take(self.fixed, torch.as_tensor(self.rng.integers(len(self.fixed.q0), size=n)))
        if self.config.strategy not in (Strategy.PRETRAINED, Strategy.FAILURES):
            return self._draw(n)
        replayed = 0 if self.failures is None else int(round(self.config.failure_fraction * n))
        fresh = n - replayed
        parts = [self._draw(fresh - fresh // 2), self._moving_starts(fresh // 2)]
        if replayed:
            parts.append(take(self.failures, torch.as_tensor(self.rng.integers(len(self.failures.q0), size=replayed))))
        return cat_pairs(*parts)

    @torch.no_grad()
    def _moving_starts(self, n: int) -> Pairs:
        """n problems starting mid-motion on the pre-trained planner's plans of bank problems:
        at a random phase toward a fresh bank goal, or (`arrival_fraction`) at the end of a
        plan that arrives moving, back to its own goal at rest."""
        if not self._given_pretrained and (self.pretrained is None or self.steps % self.config.pretrained_refresh == 0):
            self.pretrained = copy.deepcopy(self.network).eval()
        carrier = self._draw(n)
        traj = plan(self.pretrained, self.basis, *carrier[:5])
        last = traj.q.shape[1] - 1
        arrival = torch.as_tensor(self.rng.random(n) < self.config.arrival_fraction) & (carrier.q_dotd.abs().amax(1) > 0)
        phase = torch.where(arrival, last, torch.as_tensor(self.rng.integers(1, last, size=n)))
        rows = torch.arange(n)
        goals = self._draw(n)
        at_rest = arrival[:, None]
        return Pairs(traj.q[rows, phase], traj.q_dot[rows, phase], traj.q_ddot[rows, phase],
                     torch.where(at_rest, carrier.qd, goals.qd), torch.where(at_rest, 0.0, goals.q_dotd),
                     torch.where(at_rest, carrier.goal_xy, goals.goal_xy))

    def _remember_failures(self, pairs: Pairs, failed: torch.Tensor) -> None:
        if not failed.any():
            return
        new = take(pairs, failed.nonzero()[:, 0])
        kept = new if self.failures is None else cat_pairs(self.failures, new)
        self.failures = take(kept, torch.arange(max(len(kept.q0) - self.config.failure_capacity, 0), len(kept.q0)))

    def step(self) -> dict[str, float]:
        """One gradient step; returns each term, the weighted total and the terms raised."""
        pairs = self.minibatch()
        basis = self.basis.jittered(self.rng) if self.config.jitter_phases else self.basis
        traj = plan(self.network, basis, *pairs[:5])
        terms, values = self.losses.terms_and_values(traj, pairs.goal_xy, basis.s)
        if self.config.strategy is Strategy.FAILURES:
            self._remember_failures(pairs, (values.detach() > 0).any(dim=2).any(dim=1))
        total = self.weights.total(terms)
        self.optimizer.zero_grad(set_to_none=True)
        total.backward()
        torch.nn.utils.clip_grad_norm_(self.network.parameters(), 10.0)
        self.optimizer.step()
        self.weights.step(terms)
        self.steps += 1
        return {"total": float(total.detach()), **{k: float(v.detach()) for k, v in terms.items()}}

    def judge(self, pairs: Pairs) -> dict[str, float]:
        return judge(self.network, self.basis, self.losses, pairs)

    # ------------------------------------------------------------------ state
    def state_tensors(self) -> tuple[dict[str, torch.Tensor], dict]:
        tensors = {f"network.{k}": v for k, v in self.network.state_dict().items()}
        if self.pretrained is not None:  # strategy 3's planner: resuming must draw the same starts
            tensors.update({f"pretrained.{k}": v for k, v in self.pretrained.state_dict().items()})
        if self.failures is not None:
            tensors.update({f"failures.{k}": v for k, v in self.failures._asdict().items()})
        opt_tensors, opt_meta = optimizer_state("optimizer", self.optimizer)
        tensors.update(opt_tensors)
        meta = {"steps": self.steps, "alpha": dict(self.weights.alpha), "optimizer": opt_meta,
                "rng": self.rng.bit_generator.state}
        return tensors, meta

    def load_state(self, tensors: dict[str, torch.Tensor], meta: dict) -> None:
        own = self.network.state_dict()
        self.network.load_state_dict({k: tensors[f"network.{k}"] for k in own})
        if f"pretrained.{next(iter(own))}" in tensors:
            self.pretrained = copy.deepcopy(self.network).eval()
            self.pretrained.load_state_dict({k: tensors[f"pretrained.{k}"] for k in own})
        if "failures.q0" in tensors:
            self.failures = Pairs(*(tensors[f"failures.{k}"] for k in Pairs._fields))
        load_optimizer_state("optimizer", self.optimizer, tensors, meta["optimizer"])
        self.weights = LossWeights(self.config.losses, meta["alpha"])
        self.rng.bit_generator.state = meta["rng"]
        self.steps = int(meta["steps"])


@torch.no_grad()
def judge(network: CnpbNetwork, basis: SplineBasis, losses: ConstraintLosses, pairs: Pairs) -> dict[str, float]:
    """violation_rate (plans breaking any env constraint at any sample), accel_rate (plans
    whose |q̈| exceeds the acceleration term's bound somewhere), each term's mean, the
    duration's mean and max."""
    traj = plan(network, basis, *pairs[:5])
    terms, c = losses.terms_and_values(traj, pairs.goal_xy)
    return {"violation_rate": float((c > 0).any(dim=2).any(dim=1).float().mean()),
            "accel_rate": float((traj.q_ddot.abs() > losses.q_ddot_max).any(dim=2).any(dim=1).float().mean()),
            "duration_mean_s": float(traj.duration.mean()), "duration_max_s": float(traj.duration.max()),
            **{k: float(v) for k, v in terms.items()}}


TERMS_LOGGED = ("total", *LOSS_TERMS)
