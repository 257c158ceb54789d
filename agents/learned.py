"""Learned agents from checkpoints: `load_learned_agent("runs/X")` (a run's latest) or a
checkpoint folder (`runs/X/checkpoints/ckpt-000020000`).

A folder holds `learner.json` (or a pool snapshot's `policy.json`: kind, config, file
hashes) and `policy.safetensors`; the algorithm its `kind` names builds the agent (TSAC: a
`HierarchicalAgent` over ATACOM; flat SAC: over `JointVelocityAtacom`). They act in
`agents.tsac.EVAL_MODE` unless a mode is given (`ActingMode`: sample, mean, threshold).
"""

from __future__ import annotations

from pathlib import Path

from checkpoints.files import LATEST, CheckpointError, latest_checkpoint, sha256_file


def resolve_checkpoint(path: Path) -> Path:
    """The checkpoint folder for `path`: a folder with `learner.json`, a folder of checkpoints
    with `latest` (a league's `best`), or a run directory (its latest checkpoint)."""
    path = Path(path)
    if (path / "learner.json").is_file() or (path / "policy.json").is_file():
        return path
    if (path / LATEST).is_file():
        folder = latest_checkpoint(path)
        if (folder / "learner.json").is_file() or (folder / "policy.json").is_file():
            return folder
        raise CheckpointError(f"{path / LATEST} points to {folder}, which holds no policy")
    folder = latest_checkpoint(path / "checkpoints")
    if folder is not None:
        if (folder / "learner.json").is_file():
            return folder
        raise CheckpointError(f"{path / 'checkpoints' / LATEST} points to {folder}, which holds no learner.json")
    raise CheckpointError(f"{path} is neither a checkpoint folder (no learner.json) nor a run directory with checkpoints")


def load_learned_agent(path: Path, mode=None, seed: int | None = None, name: str | None = None):
    """The acting agent of the checkpoint or run at `path`, built by its algorithm (the
    checkpoint's `kind`, `agents.algorithms`); `mode`: an `ActingMode` (default `EVAL_MODE`)."""
    from agents.algorithms import algorithm, checkpoint_kind
    from agents.tsac.policy import EVAL_MODE, policy_meta
    from checkpoints.files import load_tensors

    folder = resolve_checkpoint(path)
    meta, state = policy_meta(folder)
    try:
        algo = algorithm(checkpoint_kind(state))
        config = algo.config_from_json(state["config"])
        weights = folder / state["policy"]["file"]
        tensors = load_tensors(weights, state["policy"]["sha256"])
    except (KeyError, TypeError, ValueError) as exc:
        raise CheckpointError(f"{meta} does not describe a loadable policy ({exc})") from None
    acting = algo.acting(config, mode=EVAL_MODE if mode is None else mode, seed=seed, name=name or str(path))
    acting.load(tensors, source=weights)
    acting.agent.weights_sha256 = sha256_file(weights)
    return acting.agent
