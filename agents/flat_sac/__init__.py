"""Flat SAC in joint space (the thesis's "without HRL" comparison, Fig. 4.5)."""

from agents.flat_sac.agent import JointVelocityAtacom, flat_sac_agent
from agents.flat_sac.config import flat_sac_config

__all__ = ["JointVelocityAtacom", "flat_sac_agent", "flat_sac_config"]
