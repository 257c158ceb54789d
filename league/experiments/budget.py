"""An experiment's budget: how many epochs of how many env steps each arm trains.

The thesis trains every agent 200 epochs x 20,000 env steps (4 M), the self-learning and
curriculum agents 100 of them as the origin agent first, with 20,000-step warm-ups (Table
4.1, 4.4). `scaled(env_steps)` keeps that shape on a smaller budget: ten epochs (points on
each curve) of at least `MIN_EPOCH_STEPS` (two epochs of half the budget below twice
that), half of them pre-training, and warm-ups of the
thesis's 20,000 steps or a fifth of the budget where that is less (so that every arm learns
for four fifths of its steps, as the thesis's did for 99.5 %).
"""

from __future__ import annotations

from dataclasses import dataclass

THESIS_EPOCHS = 200
THESIS_EPOCH_STEPS = 20_000
THESIS_PRETRAIN_EPOCHS = 100
THESIS_WARMUP = 20_000
MIN_EPOCH_STEPS = 2_000
"""An epoch runs past its share by up to one episode (600 steps) a worker: at 2,000 steps
that is a third at most."""
CURVE_POINTS = 10


@dataclass(frozen=True)
class Budget:
    epochs: int
    steps_per_epoch: int
    pretrain_epochs: int
    warmup: int
    """The critic's, actor's and termination's warm-up (env steps)."""

    def __post_init__(self) -> None:
        if self.epochs <= 0 or self.steps_per_epoch <= 0:
            raise ValueError(f"a budget needs epochs and steps per epoch > 0, got {self.epochs} x {self.steps_per_epoch}")
        if not 0 <= self.pretrain_epochs <= self.epochs:
            raise ValueError(f"pretrain epochs must be in [0, epochs], got {self.pretrain_epochs} of {self.epochs}")
        if self.warmup < 0:
            raise ValueError(f"warm-up must be >= 0, got {self.warmup}")

    @property
    def env_steps(self) -> int:
        return self.epochs * self.steps_per_epoch

    def describe(self) -> str:
        return (f"{self.epochs} epochs x {self.steps_per_epoch:,} env steps ({self.env_steps:,}), "
                f"pre-training {self.pretrain_epochs}, warm-up {self.warmup:,}")


THESIS_BUDGET = Budget(THESIS_EPOCHS, THESIS_EPOCH_STEPS, THESIS_PRETRAIN_EPOCHS, THESIS_WARMUP)
PRESET_BUDGETS = {"thesis": THESIS_BUDGET}


def scaled(env_steps: int) -> Budget:
    """The thesis's budget shape at `env_steps` an arm (the thesis's own from 4 M up, with
    more epochs of 20,000 beyond it)."""
    if env_steps <= 0:
        raise ValueError(f"--budget must be > 0 env steps, got {env_steps}")
    if env_steps >= THESIS_BUDGET.env_steps:
        epochs = env_steps // THESIS_EPOCH_STEPS
        return Budget(epochs, THESIS_EPOCH_STEPS, epochs // 2, THESIS_WARMUP)
    shortest = min(MIN_EPOCH_STEPS, max(1, env_steps // 2))
    steps_per_epoch = min(THESIS_EPOCH_STEPS, max(shortest, env_steps // CURVE_POINTS))
    epochs = max(1, round(env_steps / steps_per_epoch))
    return Budget(epochs, steps_per_epoch, epochs // 2, min(THESIS_WARMUP, env_steps // 5))
