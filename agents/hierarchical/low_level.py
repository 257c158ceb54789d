"""Which low level a hierarchical agent's options drive, and what an option is for it
(thesis Table 3.1).

ATACOM  (default) the option is a target (x, y) on the table, robot frame (m); ATACOM moves
        there on the constraint manifold's tangent space, every step closed-loop.
CNPB    the option is [x, y, ρ, η]: the target, the hit direction ρ (rad from +x, within
        ±60°) and the speed scale η ∈ [0, 1] of the hitting LP's velocity there; the CNP-B
        planner (`controllers.cnpb`, the shipped planner) plans a B-spline to it on each new
        target, re-planning from the commanded state.
SKILLS  the option is [x, y, ρ, η] for the motor skills the scripted baseline plays with
        (`controllers.skills.controller.SkillController`): η below 0.05 moves the mallet to
        (x, y) and stops; above, (x, y) is where the puck is met, ρ (any direction) the way
        the mallet moves through it and η × 2.2 m/s its speed (capped by the hitting LP):
        a strike (line up, run-up) at a puck that is not coming, a meet at one that is.
(x, y) is the target itself or an offset from the puck (`agents.tsac.option_frame`); with
the puck frame the target moves with the puck, so CNP-B re-plans on every step it moves.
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
    SKILLS = "skills"

    @property
    def option_box(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """(low, high) of the options in the table frame."""
        low, high = C.GEOMETRY.option_low, C.GEOMETRY.option_high
        extra_low, extra_high = self.extra_box
        return (*low, *extra_low), (*high, *extra_high)

    @property
    def extra_box(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """(low, high) of the option's entries after the target (x, y): CNP-B's (ρ, η)."""
        if self is LowLevel.CNPB:
            return (-HIT_ANGLE_MAX_RAD, 0.0), (HIT_ANGLE_MAX_RAD, 1.0)
        if self is LowLevel.SKILLS:
            return (-math.pi, 0.0), (math.pi, 1.0)
        return (), ()

    def controller(self):
        """A fresh controller of this kind (the CNP-B one on the shipped planner)."""
        if self is LowLevel.SKILLS:
            from controllers.skills.controller import SkillController

            return SkillController()
        if self is LowLevel.CNPB:
            from controllers.cnpb.controller import CnpbController
            from controllers.cnpb.shipped import load_shipped_planner

            return CnpbController(load_shipped_planner())
        from controllers.atacom import AtacomController

        return AtacomController()
