"""Every config class survives to_json -> JSON text -> from_json with a non-default value in
every field (nested configs included); bad JSON is a ValueError naming the field."""

from __future__ import annotations

import dataclasses
import enum
import json
import types
import typing
from pathlib import Path

import pytest

from agents.baseline.agent import BaselineConfig, BaselineSkill
from controllers.skills.joint_qp import JointQPConfig
from controllers.skills.tracker import TrackerConfig
from checkpoints.config_json import from_json, to_json
from agents.simple import RandomWalkConfig
from agents.hierarchical.low_level import LowLevel
from league.guard import GuardConfig
from agents.tsac import PolicyPrior, TerminationValue, TsacConfig, TsacForm
from agents.tsac.demos import DemoConfig
from agents.tsac.learner import config_from_json
from controllers.atacom import AtacomConfig
from controllers.kinematics import IKConfig
from envs.observation import PuckNoise
from envs.parallel_env import EnvConfig
from envs.physics import RandomizeConfig
from envs.rewards import RewardConfig
from envs.rules import RulesConfig
from envs.serve import ServeConfig
from envs.sim import SimConfig
from envs.tasks import TaskConfig
from league.curriculum import CurriculumConfig, CurriculumKind
from league.match import MatchConfig
from league.ratings import RatingsConfig
from league.service import LeagueConfig
from league.tournament import TournamentConfig
from league.train import TrainConfig

CONFIGS = [TsacConfig, TrainConfig, LeagueConfig, CurriculumConfig, RewardConfig, RulesConfig, ServeConfig, SimConfig,
           EnvConfig, TaskConfig, AtacomConfig, IKConfig, BaselineConfig, BaselineSkill, TrackerConfig, JointQPConfig,
           RandomWalkConfig, MatchConfig, RatingsConfig, TournamentConfig, RandomizeConfig, PuckNoise, DemoConfig,
           GuardConfig]

#: Strings that must stay valid names: another valid value for each.
OTHER_STRING = {"home": "away", "away": "home", "sl-origin": "cl-line", "ray": "local", "mean": "sample",
                "baseline": "hold", "127.0.0.1": "0.0.0.0", "tsac": "sac", "broadcast": "top", "auto": "cpu",
                "nominal": "noise"}


def other_value(hint, value, name: str):
    """A value of type `hint` that differs from `value` and keeps the usual constraints:
    numbers shrink by 10 % (signs, orderings and probabilities stay valid), ints grow by one."""
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin in (typing.Union, types.UnionType):
        inner = next(a for a in args if a is not type(None))
        if value is None and dataclasses.is_dataclass(inner):
            return perturbed(inner, inner())
        if value is None:
            path = Path("out/still.png") if "snapshot" in name else Path("out/video.mp4")
            return {float: 0.3, int: 5, str: "10.0.0.1:6379", Path: path}[inner]
        return other_value(inner, value, name)
    if dataclasses.is_dataclass(hint):
        return perturbed(hint, value)
    if isinstance(hint, type) and issubclass(hint, enum.Enum):
        members = list(hint)
        return members[(members.index(value) + 1) % len(members)]
    if hint is Path:
        return Path(value) / "elsewhere"
    if origin is tuple:
        inner = args[0] if args[-1] is Ellipsis else None
        return tuple(other_value(inner or a, v, name) for a, v in zip(args if inner is None else [inner] * len(value), value))
    if hint is bool:
        return not value
    if hint is int:
        return value + 1
    if hint is float:
        return value * 0.9 if value != 0 else 0.01
    if hint is str:
        return OTHER_STRING.get(value, value + "-x")
    raise AssertionError(f"no other value for field {name} of type {hint}")


def default_of(cls):
    """The class's defaults (with its required fields filled in)."""
    required = {TrainConfig: {"run_dir": Path("runs/x")}, TournamentConfig: {"agents": ("baseline", "hold")}}
    return cls(**required.get(cls, {}))


def perturbed(cls, base=None):
    base = default_of(cls) if base is None else base
    hints = typing.get_type_hints(cls)
    changes = {f.name: other_value(hints[f.name], getattr(base, f.name), f.name) for f in dataclasses.fields(cls)
               if f.init}
    if cls is TournamentConfig:
        changes["agents"] = ("baseline-weak", "hold", "random")
    if cls is CurriculumConfig:  # a kind with lines, as a custom curriculum would have
        changes["kind"] = CurriculumKind.LINE
    if cls is TrainConfig:  # the perturbed algo is flat SAC, which takes no demonstrations (nor cloning)
        changes["demos"] = dataclasses.replace(changes["demos"], steps=0, bc_updates=0)
        changes["learner"] = dataclasses.replace(changes["learner"], bc_weight=0.0)
    if cls is LeagueConfig:  # the baseline stays among the fixed opponents
        changes["fixed"] = ("baseline", "hold")
        # ... and, as for TrainConfig, the perturbed algo (flat SAC) takes no demonstrations
        changes["demos"] = dataclasses.replace(changes["demos"], steps=0, bc_updates=0)
        changes["learner"] = dataclasses.replace(changes["learner"], bc_weight=0.0)
    if cls is TsacConfig:  # offsets from the puck (the perturbed frame) need a box around zero
        # ... and ATACOM: CNP-B takes table-frame [x, y, rho, eta] (its config's round trip:
        # test_tsac_train's CNP-B run).
        changes["low_level"] = LowLevel.ATACOM
        # ... and SAC's entropy bonus: the zero-offset prior takes the baseline frame and the
        # code form (its round trip: test_guard_prior's resumed league).
        changes["prior"] = PolicyPrior.NONE
        # ... and the literal form's V stays a Monte Carlo mean (the other estimators' round
        # trips: test_tsac_train).
        if changes["form"] is TsacForm.LITERAL:
            changes["termination_value"] = TerminationValue.MONTE_CARLO
        changes["obs_dim"] = 23  # the width that means the opponent's end-effector
        low, high = changes["option_frame"].option_box
        changes["option_low"], changes["option_high"] = tuple(0.9 * v for v in low), tuple(0.9 * v for v in high)
    return dataclasses.replace(base, **changes)


@pytest.mark.parametrize("cls", CONFIGS, ids=lambda c: c.__name__)
def test_every_config_round_trips_with_non_default_values_everywhere(cls):
    config = perturbed(cls)
    text = json.dumps(to_json(config))
    assert from_json(cls, json.loads(text)) == config


ONE_OR_THE_OTHER = {TsacConfig: {"low_level", "prior"}}
"""Fields that cannot leave their defaults together with the rest (CNP-B's options are
table-frame, the perturbed frame is the puck's, the prior is the baseline frame's)."""


def test_non_default_values_really_differ_from_the_defaults():
    for cls in CONFIGS:
        config, base = perturbed(cls), default_of(cls)
        same = [f.name for f in dataclasses.fields(cls) if f.init and getattr(config, f.name) == getattr(base, f.name)
                and f.name not in ONE_OR_THE_OTHER.get(cls, ())]
        assert not same, f"{cls.__name__}: fields left at their defaults: {same}"


def test_league_config_keeps_a_custom_curriculum_through_json():
    curriculum = CurriculumConfig(kind=CurriculumKind.LINE, lines_x_robot=(1.7, 1.9, 2.2), etas=(0.8, 0.5, 0.2),
                                  line_bonus=12.5, base_reward=RewardConfig(hit=3.0))
    config = LeagueConfig(run_dir=Path("runs/c"), preset="sl-cl-line", curriculum=curriculum)
    back = LeagueConfig.from_json(json.loads(json.dumps(config.to_json())))
    assert back.curriculum == curriculum
    assert back == config


def test_a_checkpoint_written_before_the_code_form_reads_as_the_literal_form():
    obj = to_json(TsacConfig())
    del obj["form"], obj["precision"], obj["termination_value"]  # none of them existed yet
    config = config_from_json(obj)
    assert config.form.value == "literal" and config.precision.value == "float32"
    assert config.termination_value.value == "monte-carlo"


def test_a_checkpoint_written_before_the_termination_value_reads_as_the_thesis_estimate():
    obj = to_json(TsacConfig())
    del obj["termination_value"], obj["value_lr"], obj["value_hidden"]
    assert config_from_json(obj).termination_value.value == "monte-carlo"


@pytest.mark.parametrize(("change", "message"), [
    ({"gamma": "0.9"}, "TsacConfig.gamma"),
    ({"hidden": 256}, "TsacConfig.hidden"),
    ({"form": "neither"}, "TsacConfig.form"),
    ({"prior_std": "wide"}, "TsacConfig.prior_std: expected one of"),  # neither a number nor a list
    ({"surprise": 1}, "no field"),
])
def test_bad_json_is_a_value_error_naming_the_field(change, message):
    obj = to_json(TsacConfig()) | change
    with pytest.raises(ValueError, match=message):
        from_json(TsacConfig, obj)
