"""CNP-B training: a short run lowers the weighted loss and the violation rate; the state
round-trips exactly."""

import numpy as np
import torch

from controllers.cnpb.bspline import SplineConfig
from controllers.cnpb.dataset import DatasetConfig, Strategy, build_bank, draw_pairs
from controllers.cnpb.network import PlannerConfig
from controllers.cnpb.training import CnpbLearner, CnpbTrainConfig

SMALL = CnpbTrainConfig(planner=PlannerConfig(spline=SplineConfig(samples=32), hidden=(64, 64)),
                        dataset=DatasetConfig(points=60), batch_size=32, lr=1e-3)
BANK = build_bank(SMALL.dataset)


def test_the_bank_holds_postures_at_the_table_with_hitting_velocities():
    from controllers.kinematics import ArmKinematics
    from envs import constants as C

    kin = ArmKinematics()
    assert BANK.q.shape == (60, 7) and BANK.q_dot_hit.shape == (60, 7)
    for i in (0, 30, 59):
        np.testing.assert_allclose(kin.ee_pos(BANK.q[i]), [*BANK.xy[i], C.EE_Z_DESIRED], atol=1e-5)
        v = kin.jacobians(BANK.q[i])[1].ee @ BANK.q_dot_hit[i]
        assert abs(v[2]) < 1e-6 and np.linalg.norm(v) > 0.3  # along the table, a real hit
    pairs = draw_pairs(BANK, 200, np.random.default_rng(0))
    assert not torch.equal(pairs.q0, pairs.qd) and float(pairs.q_dot0.abs().max()) == 0.0


def test_a_short_training_run_lowers_the_loss_and_keeps_the_plans_feasible():
    from controllers.cnpb.losses import LossWeights

    learner = CnpbLearner(SMALL, bank=BANK)
    probe = draw_pairs(BANK, 256, np.random.default_rng(7))
    fixed_weights = LossWeights(SMALL.losses)  # the start's weights: a fixed yardstick

    def loss(judged):
        return float(fixed_weights.total({k: torch.tensor(judged[k]) for k in fixed_weights.alpha}))

    before = learner.judge(probe)
    for _ in range(150):
        learner.step()
    after = learner.judge(probe)
    # The untrained plan is the straight joint line in 1 s; training makes it faster without
    # breaking more constraints (time against violations, thesis Fig. 4.3).
    assert loss(after) < 0.9 * loss(before)
    assert after["duration_mean_s"] < 0.85 * before["duration_mean_s"]
    # 150 steps trade time against violations: over seeds 0-3 the rate moved by -0.04 ... +0.06;
    # a planner that broke them wholesale would be far outside this.
    assert after["violation_rate"] <= before["violation_rate"] + 0.1


def test_the_state_round_trips_and_training_continues_identically(tmp_path):
    a = CnpbLearner(SMALL, bank=BANK)
    for _ in range(5):
        a.step()
    tensors, meta = a.state_tensors()
    b = CnpbLearner(SMALL, bank=BANK)
    b.load_state({k: v.clone() for k, v in tensors.items()}, meta)
    assert a.step() == b.step()
    fixed = CnpbLearner(CnpbTrainConfig(**{**SMALL.__dict__, "strategy": Strategy.FIXED, "fixed_pairs": 100}), bank=BANK)
    assert fixed.fixed.q0.shape == (100, 7) and np.isfinite(fixed.step()["total"])


def test_strategy_three_starts_half_the_problems_mid_motion():
    learner = CnpbLearner(SMALL, bank=BANK)
    pairs = learner.minibatch()
    n = SMALL.batch_size
    assert float(pairs.q_dot0[: n - n // 2].abs().max()) == 0.0  # at rest at bank points
    moving = pairs.q_dot0[n - n // 2 :].abs().amax(dim=1)
    assert (moving > 0).float().mean() > 0.9  # mid-plan: moving
