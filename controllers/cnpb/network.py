"""CNP-B's network: start and goal joint states in, the free control points of the joint
spline and the time spline's control points out (Kicki et al., Fig. 2.1 of the thesis).

Inputs are normalised — q by π, q̇ by q̇_max, q̈ by `q_ddot_scale` — and the joint points are
predicted as offsets from a linear-interpolation prior between q₀ and q_d (an untrained
network plans a straight joint-space line). The time spline's points are softplus of the
output plus a bias that makes an untrained plan last `initial_duration_s`.

`CnpbNetwork.frozen()` is the same forward pass in numpy on a snapshot of the weights: the
controller plans with it (a call on a batch of two takes ~35 µs there against ~95 µs in torch,
whose dispatch dominates at that size).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import torch
from torch import nn

from controllers.cnpb.arrays import namespace, softplus
from controllers.cnpb.bspline import SplineBasis, SplineConfig, Trajectory, control_points, evaluate
from envs import constants as C


@dataclass(frozen=True)
class PlannerConfig:
    spline: SplineConfig = field(default_factory=SplineConfig)
    hidden: tuple[int, ...] = (256, 256, 256)
    q_ddot_scale: float = 10.0
    """rad/s² that the start acceleration is divided by."""
    initial_duration_s: float = 1.0
    offset_scale_rad: float = 0.5
    """The joint offsets' scale: output × this (rad)."""

    def __post_init__(self) -> None:
        if not self.hidden or any(h <= 0 for h in self.hidden):
            raise ValueError(f"hidden layers must be positive, got {self.hidden}")
        if self.q_ddot_scale <= 0 or self.initial_duration_s <= 0 or self.offset_scale_rad <= 0:
            raise ValueError("q_ddot_scale, initial_duration_s and offset_scale_rad must be > 0")


class CnpbNetwork(nn.Module):
    def __init__(self, config: PlannerConfig = PlannerConfig()) -> None:
        super().__init__()
        self.config = config
        spline = config.spline
        layers, width = [], 5 * C.N_JOINTS
        for h in config.hidden:
            layers += [nn.Linear(width, h), nn.Tanh()]
            width = h
        self.body = nn.Sequential(*layers)
        self.points_head = nn.Linear(width, spline.n_free * C.N_JOINTS)
        self.time_head = nn.Linear(width, spline.time_n_ctrl)
        for head in (self.points_head, self.time_head):  # start at the prior and the nominal duration
            nn.init.zeros_(head.weight)
            nn.init.zeros_(head.bias)
        rate = 1.0 / config.initial_duration_s
        self.register_buffer("time_bias", torch.tensor(math.log(math.expm1(rate))))  # softplus^-1
        self.register_buffer("q_dot_max", torch.as_tensor(C.Q_DOT_MAX, dtype=torch.float32))
        self.register_buffer("prior_weights", torch.linspace(0.0, 1.0, spline.n_free + 2)[1:-1])

    def forward(self, q0, q_dot0, q_ddot0, qd, q_dotd) -> tuple[torch.Tensor, torch.Tensor]:
        """(free joint points (B, n - 5, 7), time control points (B, R) > 0)."""
        return _outputs(self, q0, q_dot0, q_ddot0, qd, q_dotd)

    def frozen(self) -> FrozenNetwork:
        return FrozenNetwork(self)


class FrozenNetwork:
    """`CnpbNetwork`'s forward pass in numpy (float32) on a copy of its weights taken now."""

    def __init__(self, network: CnpbNetwork) -> None:
        def affine(linear: nn.Linear) -> tuple[np.ndarray, np.ndarray]:
            return np.ascontiguousarray(linear.weight.detach().cpu().numpy().T), linear.bias.detach().cpu().numpy()

        self.config = network.config
        self._body = []
        for module in network.body:
            if not isinstance(module, (nn.Linear, nn.Tanh)):
                raise TypeError(f"no numpy form for a {type(module).__name__} layer")
            self._body.append(affine(module) if isinstance(module, nn.Linear) else None)
        self._points, self._time = affine(network.points_head), affine(network.time_head)
        self.time_bias, self.q_dot_max, self.prior_weights = (
            network.get_buffer(name).cpu().numpy() for name in ("time_bias", "q_dot_max", "prior_weights"))

    def body(self, x: np.ndarray) -> np.ndarray:
        for layer in self._body:
            x = np.tanh(x) if layer is None else x @ layer[0] + layer[1]
        return x

    def points_head(self, h: np.ndarray) -> np.ndarray:
        return h @ self._points[0] + self._points[1]

    def time_head(self, h: np.ndarray) -> np.ndarray:
        return h @ self._time[0] + self._time[1]

    def __call__(self, q0, q_dot0, q_ddot0, qd, q_dotd) -> tuple[np.ndarray, np.ndarray]:
        """As `CnpbNetwork.forward`, for float32 arrays."""
        return _outputs(self, q0, q_dot0, q_ddot0, qd, q_dotd)


def _outputs(net: CnpbNetwork | FrozenNetwork, q0, q_dot0, q_ddot0, qd, q_dotd):
    """The forward pass of either form: normalise, body, offsets on the prior, positive time points."""
    cfg, xp = net.config, namespace(q0)
    x = xp.concatenate([q0 / math.pi, q_dot0 / net.q_dot_max, q_ddot0 / cfg.q_ddot_scale, qd / math.pi,
                        q_dotd / net.q_dot_max], axis=-1)
    h = net.body(x)
    prior = q0[:, None, :] + (qd - q0)[:, None, :] * net.prior_weights[None, :, None]
    free = prior + cfg.offset_scale_rad * net.points_head(h).reshape(-1, cfg.spline.n_free, C.N_JOINTS)
    r_ctrl = softplus(net.time_head(h) + net.time_bias) + 1e-3
    return free, r_ctrl


def plan(network: CnpbNetwork, basis: SplineBasis, q0, q_dot0, q_ddot0, qd, q_dotd) -> Trajectory:
    """The sampled trajectory the network plans from the start to the goal state (batched)."""
    free, r_ctrl = network(q0, q_dot0, q_ddot0, qd, q_dotd)
    return evaluate(basis, control_points(basis, q0, q_dot0, q_ddot0, qd, q_dotd, free, r_ctrl), r_ctrl)
