"""Flat SAC's entry in the algorithm registry (`agents.algorithms`): SAC over 7-D
joint-velocity directions kept safe by ATACOM (thesis Fig. 4.5, "without HRL")."""

from __future__ import annotations

from dataclasses import asdict

from agents.algorithms import Algorithm
from agents.flat_sac.agent import JointVelocityAtacom
from agents.flat_sac.config import flat_sac_config
from agents.tsac import algorithm as tsac
from agents.tsac.config import TsacConfig
from agents.tsac.learner import TsacLearner, config_from_json, config_to_json
from agents.tsac.option_frame import OptionFrame


def make_config(settings: TsacConfig) -> TsacConfig:
    """Flat SAC with the shared settings (learning rates, warm-ups, batch, ...), except what
    it fixes or sizes to its 7-D action (asdict keeps the enums)."""
    if settings.option_frame is not OptionFrame.TABLE:
        raise ValueError("flat SAC acts in joint space: an option frame applies to TSAC only")
    own = ("fixed_beta", "mc_samples", "form", "option_low", "option_high", "option_frame", "target_entropy")
    return flat_sac_config(**{k: v for k, v in asdict(settings).items() if k not in own})


def acting(config: TsacConfig, mode=None, seed: int | None = None, name: str = "flat-sac", learner=None):
    return tsac.acting(config, mode=mode, seed=seed, name=name, learner=learner, controller=JointVelocityAtacom())


ALGORITHM = Algorithm(
    kind="sac",
    summary="flat SAC in joint space through ATACOM (the thesis's comparison without hierarchy)",
    make_config=make_config,
    new_learner=lambda config, seed, device="cpu": TsacLearner(config, seed=seed, kind="sac", device=device),
    load_learner=TsacLearner.load,
    acting=acting,
    config_from_json=config_from_json,
    config_to_json=config_to_json,
)
