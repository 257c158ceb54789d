"""Acting with a TSAC high level: each step beta(s, w_prev) decides keep-or-resample.

`TsacOptionPolicy` holds the actor and the termination network (shared with a learner in
single-process training, or loaded from a checkpoint's `policy.safetensors`); its
`ActingMode` says how it terminates and picks options. Training samples both; evaluation
(`EVAL_MODE`) keeps the termination as learned (sampled from beta) and takes the mean option.
"""

from __future__ import annotations

import enum
from pathlib import Path
from typing import NamedTuple

import numpy as np
import torch

from agents.rl.networks import SquashedGaussianActor, TerminationNet
from checkpoints.files import expect_tensors, read_json
from agents.tsac.config import TsacConfig
from agents.tsac.option_frame import BaselineAnchor, OptionFrame, option_target, residual_target


class ActingMode(enum.Enum):
    """How a TSAC option policy acts.

    SAMPLE     training: end the option with probability beta(s, w), draw w ~ pi_psi(.|s).
    MEAN       evaluation (`EVAL_MODE`): end the option with probability beta, as trained,
               and take the squashed mean option. Keeps the learned switching rate.
    THRESHOLD  fully deterministic: end the option when beta > 0.5, the mean option. An
               agent whose beta stays below 0.5 never switches (its first option is frozen).
    """

    SAMPLE = "sample"
    MEAN = "mean"
    THRESHOLD = "threshold"


EVAL_MODE = ActingMode.MEAN
"""What `league play`, the tournament and the league's evaluation use unless told otherwise
(measured: README, "Evaluating learned agents")."""


class OptionChoice(NamedTuple):
    option: np.ndarray
    """The option for this step: the target (x, y, robot frame, m), or its offset from the
    puck (`TsacConfig.option_frame`)."""
    option_prev: np.ndarray
    """The option held before this step (the new one at an episode's first step)."""
    terminated: bool
    """Whether the previous option ended here (always True at an episode's first step)."""
    beta: float
    """beta(s, w_prev) (1.0 at an episode's first step)."""


class TsacOptionPolicy:
    def __init__(
        self,
        config: TsacConfig,
        actor: SquashedGaussianActor,
        termination: TerminationNet,
        mode: ActingMode = ActingMode.SAMPLE,
        seed: int | None = None,
    ) -> None:
        self.config = config
        self.actor = actor
        self.termination = termination
        self.mode = ActingMode(mode)
        self.random_options = False
        """Draw options uniformly from the box (the learner's warm-up), still terminating by beta."""
        self.generator = torch.Generator().manual_seed(0 if seed is None else seed)
        self._low = torch.tensor(config.option_low)
        self._high = torch.tensor(config.option_high)
        self._option: torch.Tensor | None = None
        self.anchor = BaselineAnchor() if config.option_frame is OptionFrame.BASELINE else None
        """The shadow baseline whose skill calls the baseline frame's options are offsets from."""
        self.switches = 0
        """Held options ended by the termination so far (an episode's first option not
        counted; never reset): the switching rate that evaluation is checked against."""

    @property
    def obs_dim(self) -> int:
        """The observation's width: 20 floats (thesis), 23 with the opponent's end-effector."""
        return self.config.obs_dim

    def reset(self, seed: int | None = None) -> None:
        if seed is not None:
            self.generator.manual_seed(seed)
        self._option = None
        if self.anchor is not None:
            self.anchor.reset(seed)

    def option(self, obs: np.ndarray) -> np.ndarray:
        return self.choose(obs).option

    def target(self, obs: np.ndarray, option: np.ndarray) -> np.ndarray:
        """The target point (robot frame, m) the low level is given for `option` at `obs`
        (in the baseline frame: the shadow baseline's call at `obs`, moved by `option`; once a step)."""
        if self.anchor is not None:
            return residual_target(self.anchor.option(obs), option)
        return option_target(self.config.option_frame, obs, option)

    def choose(self, obs: np.ndarray) -> OptionChoice:
        """Keep or end the held option at `obs` and return what was chosen."""
        obs = np.asarray(obs, dtype=np.float32)
        if obs.shape != (self.config.obs_dim,):
            raise ValueError(f"TSAC policy needs an observation of shape ({self.config.obs_dim},), got {obs.shape}")
        if not np.isfinite(obs).all():
            raise ValueError(f"TSAC policy got a non-finite observation {obs.tolist()}")
        s = torch.from_numpy(obs).unsqueeze(0)
        with torch.inference_mode():
            previous = self._option
            if previous is None:
                beta, terminate = 1.0, True
            else:
                beta = (
                    self.config.fixed_beta
                    if self.config.fixed_beta is not None
                    else float(self.termination(s, previous.unsqueeze(0)))
                )
                draw = float(torch.rand((), generator=self.generator))
                terminate = beta > 0.5 if self.mode is ActingMode.THRESHOLD else draw < beta
            if terminate:
                self.switches += previous is not None
                self._option = self._new_option(s)
            option = self._option.numpy().astype(np.float64)
        prev = option if previous is None else previous.numpy().astype(np.float64)
        return OptionChoice(option, prev, terminate, beta)

    def _new_option(self, s: torch.Tensor) -> torch.Tensor:
        if self.random_options:
            u = torch.rand(self._low.shape, generator=self.generator)
            return self._low + (self._high - self._low) * u
        if self.mode is not ActingMode.SAMPLE:
            return self.actor.mode(s)[0].clone()
        return self.actor.sample(s, self.generator)[0][0].clone()


POLICY_JSON = "policy.json"


def save_policy(folder: Path, config: TsacConfig, tensors: dict[str, torch.Tensor], kind: str = "tsac") -> str:
    """Write an acting-only snapshot (a pool entry): `policy.safetensors` + `policy.json`
    naming the algorithm `kind`; returns the weights' sha256."""
    from checkpoints.files import atomic_write_json, save_tensors
    from agents.tsac.learner import config_to_json

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    sha = save_tensors(folder / "policy.safetensors", tensors)
    atomic_write_json(folder / POLICY_JSON, {"kind": kind, "config": config_to_json(config),
                                             "policy": {"file": "policy.safetensors", "sha256": sha}})
    return sha


def policy_meta(folder: Path) -> tuple[Path, dict]:
    """The JSON of a checkpoint folder (`learner.json`) or a pool snapshot (`policy.json`)."""
    folder = Path(folder)
    meta = folder / POLICY_JSON if (folder / POLICY_JSON).is_file() else folder / "learner.json"
    return meta, read_json(meta)


def new_policy(config: TsacConfig, mode: ActingMode = ActingMode.SAMPLE, seed: int | None = None) -> TsacOptionPolicy:
    """A policy over freshly initialised actor and termination networks of `config`."""
    actor = SquashedGaussianActor(config.obs_dim, config.option_low, config.option_high, config.hidden)
    termination = TerminationNet(config.obs_dim, config.option_dim, config.hidden, config.termination_bias_init)
    return TsacOptionPolicy(config, actor, termination, mode=mode, seed=seed)


def load_policy_tensors(path: Path, tensors: dict[str, torch.Tensor], actor: torch.nn.Module, termination: torch.nn.Module) -> None:
    for prefix, module in (("actor", actor), ("termination", termination)):
        own = module.state_dict()
        expect_tensors(path, tensors, {f"{prefix}.{k}": tuple(v.shape) for k, v in own.items()})
        module.load_state_dict({k: tensors[f"{prefix}.{k}"] for k in own})
