"""CNP-B's torch forward kinematics equals pinocchio's and differentiates."""

import numpy as np
import torch

from controllers.cnpb.kinematics_torch import TorchArmKinematics
from controllers.kinematics import ArmKinematics
from envs import constants as C


def test_torch_fk_matches_pinocchio_and_its_jacobian():
    pin_kin = ArmKinematics()
    fk = TorchArmKinematics(pin_kin, dtype=torch.float64)
    rng = np.random.default_rng(0)
    qs = rng.uniform(-C.Q_MAX, C.Q_MAX, size=(20, 7))
    sites = fk.forward(torch.as_tensor(qs))
    expected = pin_kin.forward_batch(qs)
    for k, name in enumerate(("ee", "elbow", "wrist")):
        np.testing.assert_allclose(sites[name].numpy(), expected[:, k], atol=1e-12)
    q = torch.as_tensor(qs[0], dtype=torch.float64)
    jac = torch.autograd.functional.jacobian(lambda x: fk.forward(x)["ee"], q).numpy()
    np.testing.assert_allclose(jac, pin_kin.jacobians(qs[0])[1].ee, atol=1e-10)
