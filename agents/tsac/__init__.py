"""TSAC on OCAD (thesis §3.3): the learner, its config and losses, and the option policy."""

from agents.tsac.config import EntropyBonus, TsacConfig
from agents.tsac.learner import TsacLearner, TsacMetrics
from agents.tsac.policy import OptionChoice, TsacOptionPolicy, load_policy

__all__ = ["EntropyBonus", "OptionChoice", "TsacConfig", "TsacLearner", "TsacMetrics", "TsacOptionPolicy", "load_policy"]
