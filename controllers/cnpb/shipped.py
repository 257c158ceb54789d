"""Planner folders (`planner.json` + `planner.safetensors`: the network alone, sha256-checked,
no pickle) and the trained planner shipped with the package (`controllers/cnpb/planner/`),
so `CnpbController(load_shipped_planner())` works out of the box."""

from __future__ import annotations

from pathlib import Path

from checkpoints.config_json import from_json
from checkpoints.files import CheckpointError, expect_tensors, load_tensors, read_json
from controllers.cnpb.network import CnpbNetwork, PlannerConfig

PLANNER_JSON, PLANNER_WEIGHTS = "planner.json", "planner.safetensors"
SHIPPED_DIR = Path(__file__).resolve().parent / "planner"


def network_from_tensors(config: PlannerConfig, tensors: dict, where: Path) -> CnpbNetwork:
    network = CnpbNetwork(config)
    own = network.state_dict()
    expect_tensors(where, tensors, {k: tuple(v.shape) for k, v in own.items()})
    network.load_state_dict({k: tensors[k] for k in own})
    return network.eval()


def load_planner_folder(path: Path) -> CnpbNetwork:
    path = Path(path)
    meta = read_json(path / PLANNER_JSON)
    try:
        config = from_json(PlannerConfig, meta["planner"])
        weights = meta["weights"]
    except (KeyError, TypeError, ValueError) as exc:
        raise CheckpointError(f"{path / PLANNER_JSON} holds no valid planner config ({exc})") from None
    return network_from_tensors(config, load_tensors(path / weights["file"], weights["sha256"]), path)


def load_shipped_planner() -> CnpbNetwork:
    return load_planner_folder(SHIPPED_DIR)
