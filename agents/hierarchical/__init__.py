"""A high-level option policy + a low-level controller, as one agent."""

from agents.hierarchical.agent import HierarchicalAgent, OptionPolicy

__all__ = ["HierarchicalAgent", "OptionPolicy"]
