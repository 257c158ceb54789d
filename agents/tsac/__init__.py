"""TSAC on OCAD (thesis §3.3): the learner, its config and losses, and the option policy."""

from agents.tsac.config import EntropyBonus, PolicyPrior, TerminalValue, TerminationValue, TsacConfig, TsacForm
from agents.tsac.learner import TsacLearner, TsacMetrics
from agents.tsac.policy import EVAL_MODE, ActingMode, OptionChoice, TsacOptionPolicy

__all__ = ["EVAL_MODE", "ActingMode", "EntropyBonus", "OptionChoice", "PolicyPrior", "TerminalValue", "TerminationValue", "TsacConfig", "TsacForm", "TsacLearner", "TsacMetrics", "TsacOptionPolicy"]
