"""The learner's speed-ups leave its numbers as they were (benchmarks/learner_roofline.py).

Each speed-up is checked against the computation it replaced, written out here as the
reference: the same seeded learner on the same replay, run for updates past every warm-up,
must end with the same weights (float32 tolerance: a matmul over a different number of rows
may round differently) and the same metrics.
"""

from __future__ import annotations

from dataclasses import replace

import pytest
import torch

from agents.rl.replay import Batch
from agents.tsac import TsacConfig, TsacLearner
from agents.tsac.config import TerminationValue

UPDATES = 40


def _learner(config: TsacConfig, cls=TsacLearner) -> TsacLearner:
    config = replace(config, buffer_size=2_000, batch_size=64, hidden=(32, 32), critic_warmup=0, actor_warmup=0,
                     termination_warmup=0)
    learner = cls(config, seed=3)
    g = torch.Generator().manual_seed(1)
    n = config.buffer_size
    low, high = torch.tensor(config.option_low), torch.tensor(config.option_high)
    option = low + (high - low) * torch.rand(n, config.option_dim, generator=g)
    done = (torch.rand(n, generator=g) < 0.05).float()
    learner.add_batch(Batch.one_step(torch.randn(n, config.obs_dim, generator=g), option, option,
                                     torch.randn(n, generator=g), torch.randn(n, config.obs_dim, generator=g), done))
    return learner


def _weights(learner: TsacLearner) -> dict[str, torch.Tensor]:
    return {f"{name}.{k}": v.detach().clone() for name, module in learner._modules().items()
            for k, v in module.state_dict().items()}


def _assert_same_run(fast: TsacLearner, reference: TsacLearner) -> None:
    metrics = [(fast.update(), reference.update()) for _ in range(UPDATES)]
    for a, b in metrics:
        for name, x, y in zip(a._fields, a, b):
            assert x == pytest.approx(y, rel=1e-4, abs=1e-5, nan_ok=True), name
    ours, theirs = _weights(fast), _weights(reference)
    assert ours.keys() == theirs.keys()
    for name in ours:
        torch.testing.assert_close(ours[name], theirs[name], rtol=1e-4, atol=1e-5, msg=name)


class _SeparateBetaForward(TsacLearner):
    """The termination loss as it was: beta(s', w~) from a forward of its own on every row."""

    def _beta_judged(self, batch, beta_next, targets):
        return self.termination(batch.next_obs, targets.option_judged)


@pytest.mark.parametrize("value", [TerminationValue.ANTITHETIC, TerminationValue.MONTE_CARLO,
                                   TerminationValue.NETWORK])
def test_the_shared_termination_forward_gives_the_same_update(value):
    config = replace(TsacConfig(), termination_value=value, mc_samples=8, termination_bias_init=-1.0)
    fast, reference = _learner(config), _learner(config, _SeparateBetaForward)
    _assert_same_run(fast, reference)
    # The shortcut was taken: some options ended (beta ~0.27 here), most were kept.
    batch = fast.sample_batch()
    keep = fast.targets(batch, with_advantage=True).keep
    assert 0 < int((~keep).sum()) < keep.numel() // 2

