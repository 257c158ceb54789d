"""CNP-B's B-splines: basis properties, boundary conditions met exactly, time derivatives."""

import numpy as np
import pytest
import torch

from controllers.cnpb.bspline import SplineBasis, SplineConfig, basis_matrices, clamped_knots, control_points, evaluate

CONFIG = SplineConfig(samples=400)


def test_the_basis_is_a_partition_of_unity_and_nonnegative():
    s = np.linspace(0, 1, 333)
    n, dn, ddn = basis_matrices(15, 7, s)
    np.testing.assert_allclose(n.sum(axis=1), 1.0, atol=1e-12)
    assert (n >= -1e-14).all()
    # Derivatives of a partition of unity sum to zero.
    np.testing.assert_allclose(dn.sum(axis=1), 0.0, atol=1e-8)
    np.testing.assert_allclose(ddn.sum(axis=1), 0.0, atol=1e-6)
    # Clamped: the curve starts at P0 and ends at P_{n-1}.
    np.testing.assert_allclose(n[0], np.eye(15)[0], atol=1e-12)
    np.testing.assert_allclose(n[-1], np.eye(15)[-1], atol=1e-12)


def test_knots_and_bad_sizes():
    knots = clamped_knots(10, 3)
    assert len(knots) == 10 + 3 + 1 and (knots[:4] == 0).all() and (knots[-4:] == 1).all()
    with pytest.raises(ValueError):
        clamped_knots(3, 7)
    with pytest.raises(ValueError):
        SplineConfig(n_ctrl=5)


def _random_plan(rng, batch=16):
    basis = SplineBasis(CONFIG, dtype=torch.float64)
    t = lambda *shape, scale=1.0: torch.as_tensor(rng.normal(size=shape) * scale)  # noqa: E731
    q0, q_dot0, q_ddot0, qd, q_dotd = t(batch, 7), t(batch, 7), t(batch, 7, scale=3.0), t(batch, 7), t(batch, 7)
    free = t(batch, CONFIG.n_free, 7)
    r_ctrl = torch.as_tensor(rng.uniform(0.5, 3.0, size=(batch, CONFIG.time_n_ctrl)))
    points = control_points(basis, q0, q_dot0, q_ddot0, qd, q_dotd, free, r_ctrl)
    return basis, evaluate(basis, points, r_ctrl), (q0, q_dot0, q_ddot0, qd, q_dotd), r_ctrl


def test_boundary_conditions_hold_exactly_for_random_inputs():
    basis, traj, (q0, q_dot0, q_ddot0, qd, q_dotd), _ = _random_plan(np.random.default_rng(0))
    for got, want in ((traj.q[:, 0], q0), (traj.q_dot[:, 0], q_dot0), (traj.q_ddot[:, 0], q_ddot0),
                      (traj.q[:, -1], qd), (traj.q_dot[:, -1], q_dotd)):
        torch.testing.assert_close(got, want, atol=1e-8, rtol=1e-9)


def test_velocities_and_accelerations_are_the_time_derivatives_of_the_samples():
    _, traj, _, _ = _random_plan(np.random.default_rng(1), batch=4)
    t, q, q_dot = traj.t.numpy(), traj.q.numpy(), traj.q_dot.numpy()
    for b in range(4):
        fd = np.gradient(q[b], t[b], axis=0, edge_order=2)
        np.testing.assert_allclose(fd[5:-5], q_dot[b, 5:-5], rtol=2e-2, atol=2e-2 * np.abs(q_dot[b]).max())
        fd2 = np.gradient(q_dot[b], t[b], axis=0, edge_order=2)
        scale = np.abs(traj.q_ddot[b].numpy()).max()
        np.testing.assert_allclose(fd2[5:-5], traj.q_ddot[b, 5:-5].numpy(), atol=3e-2 * scale)


def test_a_constant_time_spline_gives_duration_one_over_r():
    basis = SplineBasis(CONFIG, dtype=torch.float64)
    r_ctrl = torch.full((1, CONFIG.time_n_ctrl), 2.5, dtype=torch.float64)
    points = torch.zeros(1, CONFIG.n_ctrl, 7, dtype=torch.float64)
    traj = evaluate(basis, points, r_ctrl)
    torch.testing.assert_close(traj.duration, torch.tensor([0.4], dtype=torch.float64))
    torch.testing.assert_close(traj.r, torch.full_like(traj.r, 2.5))


def test_jittered_phases_are_stratified_and_keep_the_boundary_conditions():
    basis = SplineBasis(SplineConfig(samples=34), dtype=torch.float64)
    jittered = basis.jittered(np.random.default_rng(0))
    s = jittered.s.numpy()
    assert s[0] == 0.0 and s[-1] == 1.0 and np.all(np.diff(s) > 0)
    strata = np.floor(s[1:-1] * 32).astype(int)
    assert strata.tolist() == list(range(32))  # one phase in each of the 32 strata
    assert not np.allclose(s, basis.s.numpy())
    # The boundary rows do not depend on the phases: a plan still starts and ends exactly.
    rng = np.random.default_rng(1)
    q0, qd, v0, a0, vd = (torch.as_tensor(rng.normal(size=(2, 7))) for _ in range(5))
    free = torch.as_tensor(rng.normal(size=(2, basis.config.n_free, 7)))
    r_ctrl = torch.as_tensor(rng.uniform(0.5, 2.0, size=(2, basis.config.time_n_ctrl)))
    traj = evaluate(jittered, control_points(jittered, q0, v0, a0, qd, vd, free, r_ctrl), r_ctrl)
    for got, want in ((traj.q[:, 0], q0), (traj.q_dot[:, 0], v0), (traj.q_ddot[:, 0], a0), (traj.q[:, -1], qd),
                      (traj.q_dot[:, -1], vd)):
        np.testing.assert_allclose(got.numpy(), want.numpy(), atol=1e-8)
    with pytest.raises(ValueError, match="phases must be"):
        SplineBasis(SplineConfig(samples=4), phases=np.array([0.0, 0.5, 0.4, 1.0]))


def test_numpy_arrays_give_the_same_trajectory_as_torch():
    rng = np.random.default_rng(5)
    basis_t, basis_np = SplineBasis(CONFIG, dtype=torch.float64), SplineBasis(CONFIG, dtype=np.float64)
    rows = [rng.normal(size=(3, 7)) for _ in range(5)]
    free, r_ctrl = rng.normal(size=(3, CONFIG.n_free, 7)), rng.uniform(0.5, 3.0, size=(3, CONFIG.time_n_ctrl))
    as_t = [torch.as_tensor(x) for x in (*rows, free, r_ctrl)]
    traj_t = evaluate(basis_t, control_points(basis_t, *as_t), as_t[-1])
    traj_np = evaluate(basis_np, control_points(basis_np, *rows, free, r_ctrl), r_ctrl)
    for name in ("q", "q_dot", "q_ddot", "t", "r"):
        assert isinstance(getattr(traj_np, name), np.ndarray)
        # Float64 round-off, scaled to the array's largest entry: the two libraries sum the
        # basis products in different orders (numpy's BLAS differs by CPU: 2e-12 seen on an
        # AMD EPYC for entries of order 1 beside ones of order 400).
        expected = getattr(traj_t, name).numpy()
        np.testing.assert_allclose(getattr(traj_np, name), expected, rtol=1e-12, atol=1e-12 * np.abs(expected).max())
