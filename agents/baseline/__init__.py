"""The scripted baseline opponent (DESIGN.md "The scripted baseline")."""

from agents.baseline.agent import WEAK_SKILL, BaselineAgent, BaselineConfig, BaselineSkill, Mode
from controllers.skills.tracker import PuckTracker, TrackerConfig

__all__ = ["BaselineAgent", "BaselineConfig", "BaselineSkill", "Mode", "PuckTracker", "TrackerConfig", "WEAK_SKILL"]
