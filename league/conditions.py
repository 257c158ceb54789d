"""Named table conditions an agent can be judged under: the nominal table, the identified
real table, domain randomisation, motion-capture noise and a late observation.

A condition is a set of `EnvConfig` fields (`envs.physics`, `envs.observation`); the physics
applies to the whole table, the observation's noise and delay to the sides it names (by
default the judged agent's only, so a scripted opponent keeps its view and a difference in
score is the agent's). `league play --condition`, `league tournament --condition` and
`league robustness` take these names.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from envs import EnvConfig
from envs.constants import CONTROL_DT_S
from envs.observation import PuckNoise
from envs.physics import PhysicsProfile, RandomizeConfig


@dataclass(frozen=True)
class Condition:
    name: str
    what: str
    """What differs from the nominal table, in a line (with its figures)."""
    physics: PhysicsProfile = PhysicsProfile.CHALLENGE
    randomize: RandomizeConfig | None = None
    obs_noise: PuckNoise | None = None
    obs_delay_steps: int = 0

    @property
    def perturbs_observation(self) -> bool:
        return self.obs_noise is not None or self.obs_delay_steps > 0

    def env_config(self, base: EnvConfig, observed_sides: tuple[str, ...]) -> EnvConfig:
        """`base` under this condition; the observation's noise and delay on `observed_sides`."""
        return replace(base, physics=self.physics, randomize=self.randomize, obs_noise=self.obs_noise,
                       obs_delay_steps=self.obs_delay_steps,
                       obs_sides=observed_sides if self.perturbs_observation else base.obs_sides)


_NOISE = PuckNoise()
CONDITIONS: dict[str, Condition] = {c.name: c for c in (
    Condition("nominal", "the 2023 challenge simulator's table (calibrated within 5 %), true observations"),
    Condition("real-table", "the identified real table's rims (normal speed kept 0.78 against 0.72) and puck "
                            "damping (0.21 / 0.26 1/s against 0.50)", physics=PhysicsProfile.REAL_TABLE),
    Condition("randomized", "per episode: rim restitution x 0.93-1.07, mallet restitution x 0.9-1.1, rim friction "
                            "and puck damping x 0.8-1.2, puck mass x 0.9-1.1", randomize=RandomizeConfig()),
    Condition("noise", f"motion-capture noise on the observed puck pose, the real table's identified variances "
                       f"(std {_NOISE.std[0] * 1e3:.1f} mm, {_NOISE.std[1] * 1e3:.1f} mm, "
                       f"{_NOISE.std[2] * 57.29578:.1f} deg; ~0.05 m/s on the velocities)", obs_noise=_NOISE),
    Condition("delay-20ms", f"the puck observed one control step ({CONTROL_DT_S * 1e3:.0f} ms) late",
              obs_delay_steps=1),
    Condition("all", "the real table, randomised, with the noise and the 20 ms delay",
              physics=PhysicsProfile.REAL_TABLE, randomize=RandomizeConfig(), obs_noise=_NOISE, obs_delay_steps=1),
)}
"""Every named condition; `nominal` first."""

JUDGED = ("nominal", "real-table", "randomized", "noise", "delay-20ms")
"""The conditions `league robustness` plays by default (each departure on its own)."""


def condition(name: str) -> Condition:
    """The condition called `name`; a ValueError lists the known ones."""
    try:
        return CONDITIONS[name]
    except KeyError:
        raise ValueError(f"unknown condition {name!r}; known: {', '.join(CONDITIONS)}") from None
