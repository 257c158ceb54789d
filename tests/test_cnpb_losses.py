"""CNP-B's constraint losses: zero on a feasible plan, positive on infeasible ones, and the
weight schedule raising only what stays above its threshold."""

import numpy as np
import pytest
import torch

from controllers.cnpb.bspline import SplineBasis, SplineConfig, Trajectory, control_points, evaluate
from controllers.cnpb.losses import LOSS_TERMS, ConstraintLosses, LossConfig, LossWeights, huber
from controllers.kinematics import ArmKinematics
from envs import constants as C

KIN = ArmKinematics()
LOSSES = ConstraintLosses()


def _still(q, steps=32, duration=1.0) -> Trajectory:
    q = torch.as_tensor(np.tile(q, (1, steps, 1)), dtype=torch.float32)
    t = torch.linspace(0, duration, steps)[None]
    zeros = torch.zeros_like(q)
    return Trajectory(q=q, q_dot=zeros, q_ddot=zeros, t=t, r=torch.full((1, steps), 1 / duration))


def test_huber_is_quadratic_then_linear():
    x = torch.tensor([0.0, 0.005, 0.01, 0.03])
    torch.testing.assert_close(huber(x, 0.01), torch.tensor([0.0, 0.5 * 0.005**2, 0.5 * 0.01**2, 0.01 * (0.03 - 0.005)]))


def test_a_feasible_plan_has_zero_constraint_losses():
    q = KIN.ik_table_point(np.array([0.9, 0.1]))
    terms = LOSSES.terms(_still(q), goal_xy=torch.tensor([[1.2, -0.3]]))
    for name in LOSS_TERMS:
        if name != "t_loss":
            assert float(terms[name]) < 1e-10, name
    assert float(terms["t_loss"]) == pytest.approx(1.0)


def test_infeasible_plans_have_positive_losses_of_the_broken_rule():
    q = KIN.ik_table_point(np.array([0.9, 0.1]))
    fast = _still(q)
    fast.q_dot[..., 0] = 2.0 * C.Q_DOT_MAX[0]
    terms = LOSSES.terms(fast, goal_xy=torch.tensor([[1.2, -0.3]]))
    assert float(terms["q_dot_loss"]) > 0 and float(terms["q_loss"]) < 1e-10
    lifted = q.copy()
    lifted[1] -= 0.3  # shoulder up: the mallet leaves the table surface
    assert float(LOSSES.terms(_still(lifted), goal_xy=torch.tensor([[1.2, -0.3]]))["z_loss"]) > 0
    beyond = q.copy()
    beyond[0] = 0.99 * C.Q_MAX[0]
    assert float(LOSSES.terms(_still(beyond), goal_xy=torch.tensor([[1.2, -0.3]]))["q_loss"]) > 0
    # Passing through the goal point early is the obstacle term.
    ee = KIN.ee_pos(q)
    assert float(LOSSES.terms(_still(q), goal_xy=torch.as_tensor(ee[None, :2], dtype=torch.float32))["obstacle"]) > 0


def test_losses_differentiate_to_the_control_points():
    basis = SplineBasis(SplineConfig(samples=32))
    q0 = torch.as_tensor(KIN.ik_table_point(np.array([0.8, 0.0])), dtype=torch.float32)[None]
    qd = torch.as_tensor(KIN.ik_table_point(np.array([1.1, 0.2])), dtype=torch.float32)[None]
    z = torch.zeros(1, 7)
    free = (q0 + (qd - q0) * torch.linspace(0, 1, basis.config.n_free)[:, None]).unsqueeze(0).requires_grad_(True)
    r_ctrl = torch.full((1, basis.config.time_n_ctrl), 4.0)  # 0.25 s: too fast for the joints
    traj = evaluate(basis, control_points(basis, q0, z, z, qd, z, free, r_ctrl), r_ctrl)
    terms = LOSSES.terms(traj, goal_xy=torch.tensor([[1.1, 0.2]]))
    assert float(terms["q_dot_loss"]) > 0
    LossWeights().total(terms).backward()
    assert free.grad is not None and float(free.grad.abs().sum()) > 0


def test_the_schedule_raises_a_weight_only_while_its_term_is_above_threshold():
    # gamma 0.5: a step moves alpha by 0.5 * clip(log(L / threshold), -10, 10).
    config = LossConfig(alpha_rate=0.5)
    weights = LossWeights(config)
    zero = {name: torch.tensor(0.0) for name in LOSS_TERMS}
    assert weights.step({**zero, "t_loss": torch.tensor(3.0)}) == []  # time is never bounded
    assert weights.alpha == LossWeights(config).alpha  # all at their floors: nothing moved
    at = config.thresholds["q_loss"]
    assert weights.step({**zero, "q_loss": torch.tensor(at)}) == []  # at the threshold: not above, not moved
    assert weights.alpha == LossWeights(config).alpha
    before = dict(weights.alpha)
    assert weights.step({**zero, "q_dot_loss": torch.tensor(1.0)}) == ["q_dot_loss"]
    assert weights.alpha["q_dot_loss"] == pytest.approx(before["q_dot_loss"] + 0.5 * 10.0)  # log(1e6) = 13.8, clipped
    assert all(weights.alpha[n] == before[n] for n in LOSS_TERMS if n != "q_dot_loss")
    raised = weights.alpha["q_dot_loss"]
    e = np.e  # a term e times its threshold: alpha + 0.5 exactly
    assert weights.step({**zero, "q_dot_loss": torch.tensor(e * config.thresholds["q_dot_loss"])}) == ["q_dot_loss"]
    assert weights.alpha["q_dot_loss"] == pytest.approx(raised + 0.5)
    # Below its threshold a raised weight falls back, to its start and no further.
    weights.step({**zero, "q_dot_loss": torch.tensor(config.thresholds["q_dot_loss"] / e)})
    assert weights.alpha["q_dot_loss"] == pytest.approx(raised)
    for _ in range(5):
        weights.step(zero)
    assert weights.alpha["q_dot_loss"] == before["q_dot_loss"]
    # ... and never rises past alpha_max.
    capped = LossWeights(LossConfig(alpha_rate=0.5, alpha_max=3.0))
    for _ in range(5):
        capped.step({**zero, "x_loss": torch.tensor(1.0)})
    assert capped.alpha["x_loss"] == 3.0
    weights.alpha["q_dot_loss"] = before["q_dot_loss"] + 0.5
    terms = {**zero, "q_dot_loss": torch.tensor(2.0), "t_loss": torch.tensor(1.0)}
    expected = np.exp(before["q_dot_loss"] + 0.5) * 2.0 + np.exp(before["t_loss"]) * 1.0
    assert float(weights.total(terms)) == pytest.approx(expected, rel=1e-6)
    with pytest.raises(ValueError, match="unknown CNP-B loss terms"):
        LossConfig(thresholds={"speed": 1.0})
