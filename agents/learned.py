"""Learned agents from checkpoints: `load_learned_agent("runs/X")` (a run's latest) or a
checkpoint folder (`runs/X/checkpoints/ckpt-000020000`).

A folder holds `learner.json` (config, file hashes) and `policy.safetensors` (actor and
termination weights). 2-D options make a `HierarchicalAgent` over ATACOM; 7-D actions a
`HierarchicalAgent` over `JointVelocityAtacom` (flat SAC). They act in
`agents.tsac.EVAL_MODE` unless a mode is given (`ActingMode`: sample, mean, threshold).
"""

from __future__ import annotations

from pathlib import Path

from agents.storage import LATEST, CheckpointError, latest_checkpoint, sha256_file
from envs import constants as C


def resolve_checkpoint(path: Path) -> Path:
    """The checkpoint folder for `path`: a folder with `learner.json`, or a run directory
    (its latest checkpoint)."""
    path = Path(path)
    if (path / "learner.json").is_file() or (path / "policy.json").is_file():
        return path
    folder = latest_checkpoint(path / "checkpoints")
    if folder is not None:
        if (folder / "learner.json").is_file():
            return folder
        raise CheckpointError(f"{path / 'checkpoints' / LATEST} points to {folder}, which holds no learner.json")
    raise CheckpointError(f"{path} is neither a checkpoint folder (no learner.json) nor a run directory with checkpoints")


def load_learned_agent(path: Path, mode=None, seed: int | None = None, name: str | None = None):
    """`mode`: an `ActingMode` (default `EVAL_MODE`)."""
    from agents.tsac.policy import EVAL_MODE, load_policy

    folder = resolve_checkpoint(path)
    policy = load_policy(folder, mode=EVAL_MODE if mode is None else mode, seed=seed)
    label = name or str(path)
    if policy.config.option_dim == 2:
        from agents.hierarchical import HierarchicalAgent
        from controllers.atacom import AtacomController

        agent = HierarchicalAgent(policy, AtacomController(), name=label)
    elif policy.config.option_dim == C.N_JOINTS:
        from agents.flat_sac import flat_sac_agent

        agent = flat_sac_agent(policy, name=label)
    else:
        raise CheckpointError(f"{folder}: a policy with {policy.config.option_dim}-D actions is neither TSAC nor flat SAC")
    agent.weights_sha256 = sha256_file(folder / "policy.safetensors")
    return agent
