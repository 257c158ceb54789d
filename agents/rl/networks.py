"""The networks of the learners: MLPs, stacked twin critics, a squashed-Gaussian actor and a
termination head. All take float32 tensors with a leading batch dimension.

The twin critics are one module with stacked weights evaluated by batched matmuls (`baddbmm`): one
kernel per layer for both critics, and a functional `forward(..., params)` so the actor's
loss can run through detached critic weights without building a graph into them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import torch
from torch import nn

LOG_STD_MIN = -5.0
LOG_STD_MAX = 2.0
_ATANH_CLAMP = 1.0 - 1e-6


class StackedMLP(nn.Module):
    """`members` MLPs of the same shape with stacked weights (members, fan_in, fan_out),
    evaluated together by batched matmuls: forward (B, in) -> (members, B, out), or
    (members, B) when out == 1. With one member this is still faster here than nn.Linear:
    oneDNN's batched matmul with a bias beats its addmm at these sizes."""

    def __init__(self, in_dim: int, hidden: Sequence[int], out_dim: int, members: int = 1) -> None:
        super().__init__()
        sizes = [in_dim, *hidden, out_dim]
        self.members, self.out_dim = members, out_dim
        self.weights = nn.ParameterList()
        self.biases = nn.ParameterList()
        for fan_in, fan_out in zip(sizes[:-1], sizes[1:]):
            # nn.Linear's default init, drawn per member.
            bound = 1.0 / math.sqrt(fan_in)
            self.weights.append(nn.Parameter(torch.empty(members, fan_in, fan_out).uniform_(-bound, bound)))
            self.biases.append(nn.Parameter(torch.empty(members, 1, fan_out).uniform_(-bound, bound)))

    def params(self) -> list[torch.Tensor]:
        return [t for pair in zip(self.weights, self.biases) for t in pair]

    def forward(self, x: torch.Tensor, params: Sequence[torch.Tensor] | None = None) -> torch.Tensor:
        return stacked_forward(x, self.params() if params is None else params, self.members, self.out_dim == 1)


def stacked_forward(x: torch.Tensor, params: Sequence[torch.Tensor], members: int, scalar_out: bool) -> torch.Tensor:
    """Stacked MLP on input x (B, in) with params [W1, b1, W2, b2, ...]."""
    h = x.unsqueeze(0).expand(members, -1, -1)
    last = len(params) // 2 - 1
    for i in range(last):
        h = torch.relu_(torch.baddbmm(params[2 * i + 1], h, params[2 * i]))
    if scalar_out:
        # A width-1 output layer as a product and a sum, not a matmul: it then stays exact
        # float32 when the matmuls run in bfloat16 (`Precision.BFLOAT16`), and Q-values of a
        # few hundred are not rounded to ~1 %. (In float32 it is also faster here than a
        # batched matrix-vector product: measured on the benchmarks page, learner_roofline.py.)
        return (h * params[-2].transpose(1, 2)).sum(-1) + params[-1].squeeze(-1)
    return torch.baddbmm(params[-1], h, params[-2])


class TwinCritic(StackedMLP):
    """Two Q networks Q_j(s, a), j = 1, 2: forward -> (2, B)."""

    def __init__(self, obs_dim: int, act_dim: int, hidden: Sequence[int], members: int = 2) -> None:
        super().__init__(obs_dim + act_dim, hidden, 1, members)

    def forward(self, obs: torch.Tensor, act: torch.Tensor, params: Sequence[torch.Tensor] | None = None) -> torch.Tensor:
        return super().forward(torch.cat([obs, act], dim=-1), params)


def twin_forward(x: torch.Tensor, params: Sequence[torch.Tensor], members: int) -> torch.Tensor:
    """The twin critics on a prepared input x = [s, a] (B, in): (members, B)."""
    return stacked_forward(x, params, members, scalar_out=True)


class SquashedGaussianActor(nn.Module):
    """pi(a|s): a = centre + half_range * tanh(u), u ~ N(mu(s), sigma(s)^2), per dimension.

    The affine map puts every sample inside the box [low, high]; its log-density carries the
    tanh and affine Jacobians (`log_prob_squashed`).
    """

    def __init__(self, obs_dim: int, act_low: Sequence[float], act_high: Sequence[float], hidden: Sequence[int]) -> None:
        super().__init__()
        low = torch.as_tensor(act_low, dtype=torch.float32)
        high = torch.as_tensor(act_high, dtype=torch.float32)
        if low.shape != high.shape or low.ndim != 1 or not bool((high > low).all()):
            raise ValueError(f"actor box needs 1-D low < high, got {act_low} and {act_high}")
        self.act_dim = int(low.shape[0])
        self.net = StackedMLP(obs_dim, hidden, 2 * self.act_dim)
        self.register_buffer("centre", (high + low) / 2)
        self.register_buffer("half_range", (high - low) / 2)

    def distribution(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(mean, log_std) of the Gaussian before squashing, each (B, act_dim)."""
        out = self.net(obs)[0]
        mean, log_std = out.split(self.act_dim, dim=-1)
        # CleanRL's soft bound of log_std to [LOG_STD_MIN, LOG_STD_MAX].
        log_std = LOG_STD_MIN + 0.5 * (LOG_STD_MAX - LOG_STD_MIN) * (torch.tanh(log_std) + 1.0)
        return mean, log_std

    def squash(self, mean: torch.Tensor, log_std: torch.Tensor, noise: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Reparameterised sample a = f(noise; s) and its log-density log pi(a|s)."""
        u = mean + log_std.exp() * noise
        return self.to_box(torch.tanh(u)), log_prob_squashed(noise, log_std, u, self.half_range)

    def sample(self, obs: torch.Tensor, generator: torch.Generator | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        mean, log_std = self.distribution(obs)
        noise = torch.randn(mean.shape, generator=generator, dtype=mean.dtype, device=mean.device)
        return self.squash(mean, log_std, noise)

    def mode(self, obs: torch.Tensor) -> torch.Tensor:
        """The deterministic action: the squashed mean."""
        mean, _ = self.distribution(obs)
        return self.to_box(torch.tanh(mean))

    def to_box(self, squashed: torch.Tensor) -> torch.Tensor:
        return self.centre + self.half_range * squashed

    def log_prob(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """log pi(action|s) of a given action in the box (inverts the squashing)."""
        mean, log_std = self.distribution(obs)
        squashed = ((action - self.centre) / self.half_range).clamp(-_ATANH_CLAMP, _ATANH_CLAMP)
        u = torch.atanh(squashed)
        return log_prob_squashed((u - mean) / log_std.exp(), log_std, u, self.half_range)


def log_prob_squashed(noise: torch.Tensor, log_std: torch.Tensor, u: torch.Tensor, half_range: torch.Tensor) -> torch.Tensor:
    """log N(u; mean, std) - sum log|d a / d u| for a = centre + half_range tanh(u), summed
    over the last dimension. noise = (u - mean) / std.

    log(1 - tanh(u)^2) is written as 2 (log 2 - u - softplus(-2u)), which stays finite for
    large |u| (where 1 - tanh^2 underflows).
    """
    gaussian = -0.5 * noise.pow(2) - log_std - 0.5 * math.log(2.0 * math.pi)
    log_dtanh = 2.0 * (math.log(2.0) - u - nn.functional.softplus(-2.0 * u))
    return (gaussian - log_dtanh - torch.log(half_range)).sum(-1)


class StateValueNet(nn.Module):
    """V(s): an MLP with a scalar head, forward (B, obs) -> (B,)."""

    def __init__(self, obs_dim: int, hidden: Sequence[int]) -> None:
        super().__init__()
        self.net = StackedMLP(obs_dim, hidden, 1)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.net(obs)[0]


class TerminationNet(nn.Module):
    """beta(s, w) in (0, 1): an MLP with a sigmoid head whose bias starts at `bias_init`
    (thesis code: -3, so beta starts near 0.05 and options last ~20 steps)."""

    def __init__(self, obs_dim: int, option_dim: int, hidden: Sequence[int], bias_init: float) -> None:
        super().__init__()
        self.net = StackedMLP(obs_dim + option_dim, hidden, 1)
        with torch.no_grad():
            self.net.biases[-1].fill_(bias_init)

    def forward(self, obs: torch.Tensor, option: torch.Tensor) -> torch.Tensor:
        return torch.sigmoid(self.net(torch.cat([obs, option], dim=-1))[0])
