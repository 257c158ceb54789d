"""Forward kinematics of the arm's sites for batches of joint angles, in torch (CNP-B's
constraint losses, differentiable) or numpy (the controller's checks of a plan's samples).

Built from pinocchio's model of the same MJCF (`controllers.kinematics.ArmKinematics`): each
joint's placement in its parent and the sites' positions in their joints are read once; all
seven joints turn about their local z (pinocchio: JointModelRZ — checked at construction).
Only positions are needed, so a site's point is carried from its joint to the base, right to
left, v ← R_i Rz(q_i) v + t_i, instead of multiplying 4 × 4 frames. With Rz(q) = cos q · Pxy +
sin q · K + Pz (Pxy = diag(1, 1, 0), K the quarter turn about z, Pz = diag(0, 0, 1)), a joint is
one GEMM of the fixed 9 × 3 [R_i Pxy; R_i K; R_i Pz] over all samples and sites, then
cos · u₀ + sin · u₁ + u₂ + t_i: six operations a joint, so small batches cost little dispatch.
The sites on joint 7 (mallet, wrist) travel together from joint 7; the elbow joins them at
joint 4.
"""

from __future__ import annotations

import numpy as np
import torch

from controllers.cnpb.arrays import as_array, namespace, transposed
from controllers.kinematics import ArmKinematics

_SITES = ("ee", "elbow", "wrist")


class BatchArmKinematics:
    def __init__(self, kinematics: ArmKinematics | None = None, dtype: torch.dtype | type = torch.float32) -> None:
        """`dtype`: a torch dtype for tensors, a numpy one for arrays."""
        kinematics = kinematics or ArmKinematics()
        model = kinematics.model
        placements = []
        for i in range(1, model.njoints):
            if model.joints[i].shortname() != "JointModelRZ" or model.parents[i] != i - 1:
                raise ValueError(f"expected a serial chain of z-revolute joints, joint {model.names[i]} is "
                                 f"{model.joints[i].shortname()} under {model.parents[i]}")
            placements.append(model.jointPlacements[i].homogeneous)
        placements = np.stack(placements)
        self.n_joints = len(placements)
        quarter_turn = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
        parts = (np.diag([1.0, 1.0, 0.0]), quarter_turn, np.diag([0.0, 0.0, 1.0]))
        self._turns = as_array([np.concatenate([r @ part for part in parts]) for r in placements[:, :3, :3]], dtype)  # (7, 9, 3)
        self._translations = as_array(placements[:, :3, 3, None, None], dtype)  # (7, 3, 1, 1)
        joints = {name: int(model.frames[kinematics._frame[name]].parentJoint) for name in _SITES}
        offsets = {name: model.frames[kinematics._frame[name]].placement.translation for name in _SITES}
        # Carried order: sites by joint, outermost first, so each joins the carried block at its joint.
        self._order = sorted(_SITES, key=lambda name: -joints[name])
        self._joins = {j: [name for name in self._order if joints[name] == j] for j in set(joints.values())}
        self._offsets = {name: as_array(offsets[name][:, None, None], dtype) for name in _SITES}  # (3, 1, 1)
        self.dtype = dtype

    def forward(self, q) -> dict:
        """{'ee', 'elbow', 'wrist'}: positions (..., 3) in the base frame for q (..., 7)."""
        xp = namespace(q)
        batch = q.shape[:-1]
        angles = transposed(q.reshape(-1, self.n_joints))  # (7, B)
        cos, sin = xp.cos(angles), xp.sin(angles)
        n_samples = angles.shape[1]
        points = None  # (3, sites carried, B)
        for i in range(self.n_joints - 1, -1, -1):
            # a site joining at joint i + 1: its offset broadcast over the samples, (3, 1, B)
            joining = [self._offsets[name] + 0 * angles[:1, None, :] for name in self._joins.get(i + 1, [])]
            if joining:
                points = xp.concatenate(([] if points is None else [points]) + joining, axis=1)
            u = (self._turns[i] @ points.reshape(3, -1)).reshape(3, 3, -1, n_samples)
            points = cos[i] * u[0] + sin[i] * u[1] + u[2] + self._translations[i]
        return {name: points[:, k].T.reshape(*batch, 3) for k, name in enumerate(self._order)}
