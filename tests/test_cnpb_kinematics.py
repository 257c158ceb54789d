"""CNP-B's batch forward kinematics equals pinocchio's in torch and numpy, and differentiates."""

import numpy as np
import pytest
import torch

from controllers.cnpb.kinematics_batch import BatchArmKinematics
from controllers.kinematics import ArmKinematics
from envs import constants as C


@pytest.mark.parametrize("dtype, atol", [(torch.float64, 1e-12), (np.float64, 1e-12), (np.float32, 1e-5)])
def test_batch_fk_matches_pinocchio(dtype, atol):
    pin_kin = ArmKinematics()
    fk = BatchArmKinematics(pin_kin, dtype=dtype)
    rng = np.random.default_rng(0)
    qs = rng.uniform(-C.Q_MAX, C.Q_MAX, size=(4, 5, 7))  # any leading batch shape
    q = torch.as_tensor(qs, dtype=dtype) if isinstance(dtype, torch.dtype) else qs.astype(dtype)
    sites = fk.forward(q)
    expected = pin_kin.forward_batch(qs.reshape(-1, 7)).reshape(4, 5, 3, 3)
    for k, name in enumerate(("ee", "elbow", "wrist")):
        assert sites[name].shape == (4, 5, 3)
        np.testing.assert_allclose(np.asarray(sites[name]), expected[:, :, k], atol=atol)


def test_torch_fk_differentiates_to_pinocchios_jacobian():
    pin_kin = ArmKinematics()
    fk = BatchArmKinematics(pin_kin, dtype=torch.float64)
    q = np.random.default_rng(1).uniform(-C.Q_MAX, C.Q_MAX)
    jac = torch.autograd.functional.jacobian(lambda x: fk.forward(x)["ee"], torch.as_tensor(q)).numpy()
    np.testing.assert_allclose(jac, pin_kin.jacobians(q)[1].ee, atol=1e-10)
