"""Differentiable forward kinematics of the arm in torch, for CNP-B's constraint losses.

Built from pinocchio's model of the same MJCF (`controllers.kinematics.ArmKinematics`): each
joint's placement in its parent and the sites' placements in their joints are read once; all
seven joints turn about their local z (pinocchio: JointModelRZ — checked at construction).
Then FK of a batch is seven 4 × 4 products (each one GEMM over the batch), and gradients
flow to q.
"""

from __future__ import annotations

import numpy as np
import torch

from controllers.kinematics import ArmKinematics

_SITES = ("ee", "elbow", "wrist")


class TorchArmKinematics:
    def __init__(self, kinematics: ArmKinematics | None = None, dtype: torch.dtype = torch.float32) -> None:
        kinematics = kinematics or ArmKinematics()
        model = kinematics.model
        placements, self._site_joint, sites = [], {}, {}
        for i in range(1, model.njoints):
            if model.joints[i].shortname() != "JointModelRZ" or model.parents[i] != i - 1:
                raise ValueError(f"expected a serial chain of z-revolute joints, joint {model.names[i]} is "
                                 f"{model.joints[i].shortname()} under {model.parents[i]}")
            placements.append(model.jointPlacements[i].homogeneous)
        for name in _SITES:
            frame = model.frames[kinematics._frame[name]]
            self._site_joint[name] = int(frame.parentJoint)
            sites[name] = frame.placement.homogeneous
        self.placements = torch.as_tensor(np.stack(placements), dtype=dtype)  # (7, 4, 4)
        self.sites = {k: torch.as_tensor(v, dtype=dtype) for k, v in sites.items()}
        self.dtype = dtype

    def forward(self, q: torch.Tensor) -> dict[str, torch.Tensor]:
        """{'ee', 'elbow', 'wrist'}: positions (..., 3) in the base frame for q (..., 7)."""
        batch = q.shape[:-1]
        c, s = torch.cos(q)[..., None], torch.sin(q)[..., None]
        transform = None
        at_joint = []
        for i in range(q.shape[-1]):
            # One GEMM over all samples ((B·4) x 4 by 4 x 4: a broadcast matmul would run
            # one tiny product per sample, 3x slower at 768 samples), then Rz(q_i), which
            # turns only the first two columns.
            m = self.placements[i].expand(*batch, 4, 4) if transform is None else \
                (transform.reshape(-1, 4) @ self.placements[i]).reshape(*batch, 4, 4)
            col0, col1 = m[..., 0], m[..., 1]
            ci, si = c[..., i, :], s[..., i, :]
            transform = torch.stack([col0 * ci + col1 * si, col1 * ci - col0 * si, m[..., 2], m[..., 3]], dim=-1)
            at_joint.append(transform)
        return {name: (at_joint[self._site_joint[name] - 1].reshape(-1, 4) @ self.sites[name][:, 3]).reshape(
            *batch, 4)[..., :3] for name in _SITES}
