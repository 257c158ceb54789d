"""`league cnpb train|eval`: CNP-B's training run folder and its evaluation.

A run folder holds `cnpb.json` (the `CnpbTrainConfig`), `steps.csv` (every `log_every`
steps: each loss term, the weighted total, the log-weights α) and `checkpoints/ckpt-<step>/`
(`learner.safetensors` + `learner.json`: network, Adam, α, RNG and step count — atomic,
sha256-checked, no pickle); `--resume` continues exactly (the bank of table points is
rebuilt from its seed). A *planner* is the network alone (`planner.safetensors` +
`planner.json`, what the controller loads): `export_planner` writes one from a run.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from checkpoints.config_json import from_json, to_json
from checkpoints.files import CheckpointError, atomic_write_json, load_tensors, read_json, save_tensors
from controllers.cnpb.bspline import SplineBasis
from controllers.cnpb.dataset import DatasetConfig, build_bank, draw_pairs
from controllers.cnpb.losses import LOSS_TERMS, ConstraintLosses
from controllers.cnpb.network import CnpbNetwork
from controllers.cnpb.shipped import (PLANNER_JSON, PLANNER_WEIGHTS, load_planner_folder, load_shipped_planner,
                                     network_from_tensors)
from controllers.cnpb.training import TERMS_LOGGED, CnpbLearner, CnpbTrainConfig, judge
from league.csv_log import fmt
from league.run_dir import RunDir

STEP_FIELDS = ("step", *TERMS_LOGGED, *(f"alpha_{t}" for t in LOSS_TERMS), "wall_s")


@dataclass(frozen=True)
class RunSettings:
    log_every: int = 50
    checkpoint_every: int = 500


class CnpbRun:
    def __init__(self, config: CnpbTrainConfig, run_dir: Path, resume: bool = False,
                 settings: RunSettings = RunSettings()) -> None:
        self.folder = RunDir(run_dir, "cnpb.json", what="CNP-B run")
        self.settings = settings
        if resume:
            self.config, state, tensors, checkpoint = _latest_state(self.folder)
            self.learner = CnpbLearner(self.config)
            try:
                self.learner.load_state(tensors, state)
            except (KeyError, ValueError, RuntimeError) as exc:
                raise CheckpointError(f"checkpoint {checkpoint} does not load ({exc})") from None
        else:
            self.config = config
            self.folder.create(to_json(config))
            self.learner = CnpbLearner(config)
        self.log = self.folder.log("steps.csv", STEP_FIELDS, keep_rows=self.learner.steps // settings.log_every
                                   if resume else None)

    def run(self, progress: bool = True) -> dict:
        from tqdm import tqdm

        cfg, learner = self.config, self.learner
        bar = tqdm(total=cfg.steps, initial=learner.steps, unit="step", disable=not progress, desc="cnpb",
                   mininterval=1.0, dynamic_ncols=True)
        row: dict = {}
        start = time.perf_counter()
        try:
            while learner.steps < cfg.steps:
                terms = learner.step()
                bar.update(1)
                if learner.steps % self.settings.log_every == 0:
                    row = {"step": learner.steps, **terms, **{f"alpha_{k}": v for k, v in learner.weights.alpha.items()},
                           "wall_s": time.perf_counter() - start}
                    self.log.append({k: fmt(v) for k, v in row.items()})
                    bar.set_postfix(total=f"{terms['total']:.3g}", T=f"{terms['t_loss']:.2f}s", refresh=False)
                if learner.steps % self.settings.checkpoint_every == 0 or learner.steps == cfg.steps:
                    self.save_checkpoint()
        except KeyboardInterrupt:
            self.save_checkpoint()
            raise
        finally:
            bar.close()
        return row or {"step": learner.steps}

    def save_checkpoint(self) -> Path:
        def fill(folder: Path) -> None:
            tensors, meta = self.learner.state_tensors()
            meta["weights"] = {"file": "learner.safetensors", "sha256": save_tensors(folder / "learner.safetensors", tensors)}
            atomic_write_json(folder / "learner.json", meta)

        return self.folder.checkpoint(f"ckpt-{self.learner.steps:07d}", fill)


def config_from_json(obj: dict) -> CnpbTrainConfig:
    try:
        return from_json(CnpbTrainConfig, obj)
    except (TypeError, ValueError) as exc:
        raise CheckpointError(f"cnpb.json holds an invalid CNP-B config ({exc})") from None


def _latest_state(run: RunDir) -> tuple[CnpbTrainConfig, dict, dict[str, torch.Tensor], Path]:
    """(config, learner.json, its checked tensors, checkpoint folder) of a run's latest checkpoint."""
    checkpoint = run.latest()
    config = config_from_json(read_json(run.config_path))
    state = read_json(checkpoint / "learner.json")
    return config, state, load_tensors(checkpoint / state["weights"]["file"], state["weights"]["sha256"]), checkpoint


def _latest_network(run_dir: Path) -> tuple[CnpbTrainConfig, dict[str, torch.Tensor], int, Path]:
    """(config, the network's tensors, steps, checkpoint folder) of a run's latest checkpoint."""
    config, state, tensors, checkpoint = _latest_state(RunDir(run_dir, "cnpb.json", what="CNP-B run"))
    weights = {k.removeprefix("network."): v for k, v in tensors.items() if k.startswith("network.")}
    return config, weights, int(state["steps"]), checkpoint


def export_planner(run_dir: Path, out: Path) -> str:
    """Write the run's latest network as a planner folder; returns the weights' sha256."""
    config, weights, steps, _ = _latest_network(run_dir)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    sha = save_tensors(out / PLANNER_WEIGHTS, weights)
    atomic_write_json(out / PLANNER_JSON, {"planner": to_json(config.planner), "steps": steps,
                                           "weights": {"file": PLANNER_WEIGHTS, "sha256": sha}})
    return sha


SHIPPED = "shipped"
"""The name of the planner shipped with the package, wherever it is installed."""


def load_planner(path: Path) -> CnpbNetwork:
    """A planner folder (`planner.json`), a training run (its latest checkpoint's network) or
    `shipped`, the package's own planner (unless a folder of that name is here)."""
    path = Path(path)
    if str(path) == SHIPPED and not path.exists():
        return load_shipped_planner()
    if (path / PLANNER_JSON).is_file():
        return load_planner_folder(path)
    if not (path / "cnpb.json").is_file():
        raise CheckpointError(f"{path} is neither a CNP-B planner ({PLANNER_JSON}) nor a CNP-B run (cnpb.json)")
    config, weights, _, checkpoint = _latest_network(path)
    return network_from_tensors(config.planner, weights, checkpoint)


def evaluate_planner(network: CnpbNetwork, problems: int = 512, seed: int = 123, bank_points: int = 500) -> dict:
    """The planner on `problems` fresh start/goal pairs (a bank of its own seed): violation
    rate, loss terms and durations (`training.judge`)."""
    bank = build_bank(DatasetConfig(points=bank_points, seed=seed))
    return judge(network, SplineBasis(network.config.spline), ConstraintLosses(),
                 draw_pairs(bank, problems, np.random.default_rng(seed)))
