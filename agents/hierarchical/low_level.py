"""Which low level a hierarchical agent's options drive, and what an option is for it
(thesis Table 3.1).

ATACOM  (default) the option is a target (x, y) on the table, robot frame (m); ATACOM moves
        there on the constraint manifold's tangent space, every step closed-loop.
CNPB    the option is [x, y, ρ, η]: the target, the hit direction ρ (rad from +x, within
        ±60°) and the speed scale η ∈ [0, 1] of the hitting LP's velocity there; the CNP-B
        planner (`controllers.cnpb`, the shipped planner) plans a B-spline to it on each new
        option, re-planning from the commanded state.
"""

from __future__ import annotations

import enum
import math

from envs import constants as C

HIT_ANGLE_MAX_RAD = math.pi / 3
"""ρ's range, ±60°: the CNP-B training bank's hitting directions (`DatasetConfig.max_angle_deg`)."""


class LowLevel(enum.Enum):
    ATACOM = "atacom"
    CNPB = "cnpb"

    @property
    def option_box(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """(low, high) of the options in the table frame."""
        low, high = C.GEOMETRY.option_low, C.GEOMETRY.option_high
        if self is LowLevel.CNPB:
            return (*low, -HIT_ANGLE_MAX_RAD, 0.0), (*high, HIT_ANGLE_MAX_RAD, 1.0)
        return low, high

    def controller(self):
        """A fresh controller of this kind (the CNP-B one on the shipped planner)."""
        if self is LowLevel.CNPB:
            from controllers.cnpb.controller import CnpbController
            from controllers.cnpb.shipped import load_shipped_planner

            return CnpbController(load_shipped_planner())
        from controllers.atacom import AtacomController

        return AtacomController()
