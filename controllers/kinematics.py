"""Arm kinematics with pinocchio, built from the same MJCF the simulator loads.

One source of truth: `envs/assets/iiwa14.xml` is parsed by pinocchio's MJCF reader; the
mallet's passive universal joint is locked (it does not move the end-effector point), which
leaves the 7 arm joints. Everything is in the robot's base frame: forward kinematics of the
end-effector, elbow (link 4 origin) and wrist (link 7 origin), their linear Jacobians, and
damped-least-squares IK of an end-effector point at table height.
"""

from __future__ import annotations

import math

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from envs import constants as C

_UNIVERSAL_JOINT = "Composite_universal_y"  # pinocchio's name for the two universal hinges
_SITES = ("ee", "elbow", "wrist")


@dataclass(frozen=True)
class SitePositions:
    """Positions (m) in the robot's base frame."""

    ee: np.ndarray
    elbow: np.ndarray
    wrist: np.ndarray


@dataclass(frozen=True)
class SiteJacobians:
    """Linear-velocity Jacobians (3, 7) of the sites, base-frame axes."""

    ee: np.ndarray
    elbow: np.ndarray
    wrist: np.ndarray


class IKError(RuntimeError):
    """The IK did not reach the target (unreachable or out of the joint limits)."""


@dataclass(frozen=True)
class IKConfig:
    damping: float = 1e-4
    """Levenberg damping of the least-squares step."""
    tolerance_m: float = 1e-6
    max_iterations: int = 200
    posture_gain: float = 0.05
    """Null-space pull toward the start posture per iteration, keeps the solution near it."""


class ArmKinematics:
    def __init__(self, mjcf_path: Path = C.ROBOT_XML) -> None:
        full = pin.buildModelFromMJCF(str(mjcf_path))
        locked = [full.getJointId(_UNIVERSAL_JOINT)]
        self.model = pin.buildReducedModel(full, locked, pin.neutral(full))
        if self.model.nq != C.N_JOINTS:
            raise RuntimeError(f"expected a {C.N_JOINTS}-joint arm in {mjcf_path}, got nq={self.model.nq}")
        self.data = self.model.createData()
        self._frame = {
            name: self.model.getFrameId(name, pin.FrameType.OP_FRAME) for name in _SITES
        }
        self.q_lower = self.model.lowerPositionLimit.copy()
        self.q_upper = self.model.upperPositionLimit.copy()

    # ------------------------------------------------------------------ forward
    def forward(self, q: np.ndarray) -> SitePositions:
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        oMf = self.data.oMf
        return SitePositions(*(oMf[self._frame[s]].translation.copy() for s in _SITES))

    def ee_pos(self, q: np.ndarray) -> np.ndarray:
        return self.forward(q).ee

    def forward_batch(self, qs: np.ndarray) -> np.ndarray:
        """(N, 3, 3): per configuration the ee, elbow and wrist positions."""
        out = np.empty((len(qs), 3, 3))
        for i, q in enumerate(np.asarray(qs, dtype=float)):
            pin.framesForwardKinematics(self.model, self.data, q)
            for k, s in enumerate(_SITES):
                out[i, k] = self.data.oMf[self._frame[s]].translation
        return out

    def jacobians(self, q: np.ndarray) -> tuple[SitePositions, SiteJacobians]:
        """Positions and linear Jacobians of the three sites at `q` (one kinematics pass)."""
        q = np.asarray(q, dtype=float)
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        frame = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        positions = SitePositions(
            *(self.data.oMf[self._frame[s]].translation.copy() for s in _SITES)
        )
        jacobians = SiteJacobians(
            *(pin.getFrameJacobian(self.model, self.data, self._frame[s], frame)[:3] for s in _SITES)
        )
        return positions, jacobians

    def ee_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The end-effector's position and linear Jacobian (3, n) at `q`: `jacobians` for
        that site alone (what IK needs, at half its cost)."""
        frame = self._frame["ee"]
        jac = pin.computeFrameJacobian(self.model, self.data, np.asarray(q, dtype=float), frame,
                                       pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        return self.data.oMf[frame].translation.copy(), jac[:3]

    # ------------------------------------------------------------------ inverse
    def ik_table_point(
        self,
        xy: np.ndarray,
        q_init: np.ndarray = C.Q_HOME,
        z: float = C.EE_Z_DESIRED,
        config: IKConfig = IKConfig(),
    ) -> np.ndarray:
        """Joint angles putting the end-effector at (x, y, z) (robot frame), near `q_init`.

        Damped least squares on the position error with a weak null-space pull toward the
        start posture; raises `IKError` when it does not converge within the joint limits.
        """
        target = np.array([xy[0], xy[1], z], dtype=float)
        if not np.all(np.isfinite(target)):
            raise ValueError(f"IK target must be finite, got {target}")
        q = np.array(q_init, dtype=float)
        q_rest = q.copy()
        # The constants out of the loop and one norm per iteration: the same operations on the
        # same numbers (bit for bit: the baseline's matches depend on them), ~1/3 faster.
        eye, eye3 = np.eye(C.N_JOINTS), np.eye(3)
        damping = config.damping * eye3
        for _ in range(config.max_iterations):
            ee, jac = self.ee_jacobian(q)
            error = target - ee
            distance = math.sqrt(error @ error)
            if distance < config.tolerance_m:
                return q
            pinv = jac.T @ np.linalg.solve(jac @ jac.T + damping, eye3)
            step = pinv @ error
            if distance > 1e-4:  # posture pull while far; pure DLS to polish
                step += (eye - pinv @ jac) @ (config.posture_gain * (q_rest - q))
            q = np.minimum(np.maximum(q + step, self.q_lower), self.q_upper)
        raise IKError(f"IK did not reach {target} (error {distance:.2e} m)")
