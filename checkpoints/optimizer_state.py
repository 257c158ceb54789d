"""An optimiser's state as flat tensors + JSON, so checkpoints need no pickle."""

from __future__ import annotations

import torch


def optimizer_state(prefix: str, optimizer: torch.optim.Optimizer) -> tuple[dict[str, torch.Tensor], dict]:
    """(tensors, json) of an optimiser's state_dict: tensors named prefix/param/key."""
    state = optimizer.state_dict()
    tensors: dict[str, torch.Tensor] = {}
    scalars: dict[str, dict] = {}
    for index, entry in state["state"].items():
        for key, value in entry.items():
            if torch.is_tensor(value):
                tensors[f"{prefix}/{index}/{key}"] = value.reshape(value.shape)
            else:
                scalars.setdefault(str(index), {})[key] = value
    return tensors, {"param_groups": state["param_groups"], "scalars": scalars}


def load_optimizer_state(prefix: str, optimizer: torch.optim.Optimizer, tensors: dict[str, torch.Tensor], meta: dict,
                         source: str = "the checkpoint") -> None:
    """Restore `optimizer` from `optimizer_state`'s output. A state tensor that is not a scalar
    (Adam's moments) must have its parameter's shape: torch would load another silently."""
    from checkpoints.files import CheckpointError

    params = [p for group in optimizer.param_groups for p in group["params"]]
    state: dict[int, dict] = {}
    for name, value in tensors.items():
        head, _, rest = name.partition("/")
        if head != prefix:
            continue
        index, _, key = rest.partition("/")
        if int(index) >= len(params):
            raise CheckpointError(f"checkpoint file {source}: tensor {name!r} is the state of parameter {index}, "
                                  f"but the optimiser has {len(params)}")
        expected = tuple(params[int(index)].shape)
        if value.ndim > 0 and tuple(value.shape) != expected:
            raise CheckpointError(f"checkpoint file {source}: tensor {name!r} has shape {tuple(value.shape)}, "
                                  f"expected {expected}")
        state.setdefault(int(index), {})[key] = value.clone()
    for index, entry in meta.get("scalars", {}).items():
        state.setdefault(int(index), {}).update(entry)
    optimizer.load_state_dict({"state": state, "param_groups": meta["param_groups"]})
