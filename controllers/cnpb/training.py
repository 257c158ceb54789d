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

from agents.rl.optim import load_optimizer_state, optimizer_state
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
    """`Strategy.PRETRAINED` without a given planner: the mid-motion starts come from a frozen
    copy of the network being trained, refreshed every this many steps."""

    def __post_init__(self) -> None:
        for name in ("fixed_pairs", "steps", "batch_size"):
            if getattr(self, name) <= 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")
        if not self.lr > 0:
            raise ValueError(f"lr must be > 0, got {self.lr}")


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
        """Where strategy 3's mid-motion starts come from (None: a refreshed frozen copy)."""
        self._given_pretrained = pretrained is not None

    def minibatch(self) -> Pairs:
        n = self.config.batch_size
        if self.fixed is not None:
            return take(self.fixed, torch.as_tensor(self.rng.integers(len(self.fixed.q0), size=n)))
        if self.config.strategy is Strategy.PRETRAINED:
            return cat_pairs(draw_pairs(self.bank, n - n // 2, self.rng), self._moving_starts(n // 2))
        return draw_pairs(self.bank, n, self.rng)

    @torch.no_grad()
    def _moving_starts(self, n: int) -> Pairs:
        """n problems starting at a random phase of the pre-trained planner's plans of bank
        problems, toward fresh bank goals."""
        if not self._given_pretrained and (self.pretrained is None or self.steps % self.config.pretrained_refresh == 0):
            self.pretrained = copy.deepcopy(self.network).eval()
        carrier = draw_pairs(self.bank, n, self.rng)
        traj = plan(self.pretrained, self.basis, *carrier[:5])
        phase = torch.as_tensor(self.rng.integers(1, traj.q.shape[1] - 1, size=n))
        rows = torch.arange(n)
        goals = draw_pairs(self.bank, n, self.rng)
        return Pairs(traj.q[rows, phase], traj.q_dot[rows, phase], traj.q_ddot[rows, phase], goals.qd, goals.q_dotd,
                     goals.goal_xy)

    def step(self) -> dict[str, float]:
        """One gradient step; returns each term, the weighted total and the terms raised."""
        pairs = self.minibatch()
        traj = plan(self.network, self.basis, *pairs[:5])
        terms = self.losses.terms(traj, pairs.goal_xy)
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
        load_optimizer_state("optimizer", self.optimizer, tensors, meta["optimizer"])
        self.weights = LossWeights(self.config.losses, meta["alpha"])
        self.rng.bit_generator.state = meta["rng"]
        self.steps = int(meta["steps"])


@torch.no_grad()
def judge(network: CnpbNetwork, basis: SplineBasis, losses: ConstraintLosses, pairs: Pairs) -> dict[str, float]:
    """violation_rate (plans breaking any env constraint at any sample), each term's mean,
    the duration's mean and max."""
    traj = plan(network, basis, *pairs[:5])
    terms, c = losses.terms_and_values(traj, pairs.goal_xy)
    return {"violation_rate": float((c > 0).any(dim=2).any(dim=1).float().mean()),
            "duration_mean_s": float(traj.duration.mean()), "duration_max_s": float(traj.duration.max()),
            **{k: float(v) for k, v in terms.items()}}


TERMS_LOGGED = ("total", *LOSS_TERMS)
