"""TSAC's entry in the algorithm registry (`agents.algorithms`): the hierarchical agent,
TSAC options over ATACOM."""

from __future__ import annotations

from pathlib import Path

from agents.algorithms import Acting, Algorithm
from agents.tsac.config import TsacConfig
from agents.tsac.learner import TsacLearner, config_from_json, config_to_json
from agents.tsac.policy import ActingMode, load_policy_tensors, new_policy


def acting(config: TsacConfig, mode: ActingMode | None = None, seed: int | None = None, name: str = "tsac",
           learner: TsacLearner | None = None, controller=None) -> Acting:
    """A `HierarchicalAgent`: the option policy over `controller` (default: a fresh one of the
    config's `low_level`), on fresh
    networks, or on a CPU `learner`'s own actor and termination (single-process training:
    every update acts at once; a learner on an accelerator acts through CPU copies that the
    trainer refreshes with `load`)."""
    from agents.hierarchical import HierarchicalAgent
    from agents.tsac.policy import TsacOptionPolicy

    mode = mode or ActingMode.SAMPLE
    if learner is None or learner.device.type != "cpu":  # an accelerator's learner publishes copies (`load`)
        policy = new_policy(config, mode=mode, seed=seed)
    else:
        policy = TsacOptionPolicy(config, learner.actor, learner.termination, mode=mode, seed=seed)
    agent = HierarchicalAgent(policy, controller or config.low_level.controller(), name=name)

    def load(tensors, source: Path = Path("<published weights>")) -> None:
        load_policy_tensors(source, tensors, policy.actor, policy.termination)

    return Acting(agent, policy, load)


ALGORITHM = Algorithm(
    kind="tsac",
    summary="TSAC options over ATACOM (target points) or CNP-B, the thesis's hierarchical agent",
    make_config=lambda settings: settings,
    new_learner=lambda config, seed, device="cpu": TsacLearner(config, seed=seed, kind="tsac", device=device),
    load_learner=TsacLearner.load,
    acting=acting,
    config_from_json=config_from_json,
    config_to_json=config_to_json,
)
