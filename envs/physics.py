"""The table's contact and friction parameters: named physics profiles, their per-episode
randomisation, and writing them into a compiled model.

Contacts use MuJoCo's time-constant / damping-ratio form of `solref` (the 2023 challenge
simulator's own form), so a contact's restitution follows from its damping ratio and does
not depend on the masses involved. Puck friction with the table is the slides' linear
damping: free flight decays at damping / mass per second.

Profiles (figures measured by `envs.physics_probe`; targets in shared/DESIGN.md):
    challenge    the 2023 Robot Air Hockey Challenge simulator, which the thesis trained and
                 evaluated in: rim bounce keeps ~0.72 normal / ~0.82 tangential speed, a
                 strike sends a resting puck off at ~1.49 x the mallet's speed, 0.50 /s decay.
    real-table   the real table as identified for the challenge baseline's Kalman filter:
                 normal 0.79, tangential 0.84, decay 0.2125 /s (x) and 0.2562 /s (y).
"""

from __future__ import annotations

import enum
import math
from dataclasses import asdict, dataclass, replace

import mujoco
import numpy as np

from envs import constants as C


class PhysicsProfile(enum.Enum):
    CHALLENGE = "challenge"
    REAL_TABLE = "real-table"


@dataclass(frozen=True)
class PhysicsParams:
    """What a profile sets (SI units). Time constants in s; damping ratios dimensionless."""

    rim_timeconst_s: float
    rim_dampratio: float
    """Sets the rim bounce's normal restitution."""
    rim_friction: float
    """Sliding friction of puck on rim: sets how much tangential speed a bounce keeps (and
    the spin it gives)."""
    mallet_timeconst_s: float
    mallet_dampratio: float
    """Sets the strike's puck-out / mallet-in speed ratio (the mallet is frictionless)."""
    puck_damping_x: float
    """N s/m on the puck's x slide: decay per s = puck_damping_x / puck_mass_kg."""
    puck_damping_y: float
    puck_mass_kg: float = 0.01
    rim_solimp: tuple[float, float, float, float, float] = (0.99, 0.999, 0.001, 0.5, 2.0)
    mallet_solimp: tuple[float, float, float, float, float] = (0.99, 0.999, 0.001, 0.5, 2.0)

    def __post_init__(self) -> None:
        for name in ("rim_timeconst_s", "mallet_timeconst_s", "puck_mass_kg"):
            if not getattr(self, name) > 0:
                raise ValueError(f"PhysicsParams.{name} must be > 0, got {getattr(self, name)}")
        for name in ("rim_dampratio", "mallet_dampratio"):
            if not 0 < getattr(self, name) <= 1:
                raise ValueError(f"PhysicsParams.{name} must be in (0, 1], got {getattr(self, name)}")
        for name in ("rim_friction", "puck_damping_x", "puck_damping_y"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"PhysicsParams.{name} must be >= 0, got {getattr(self, name)}")

    def to_info(self) -> dict[str, float]:
        """Flat, JSON-ready: what `reset` reports in `infos` when the physics is randomised."""
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(self).items()}


# The simulator's puck (damping 0.005, 0.01 kg) is taken as it is; its mallet's solref
# (0.02 0.3) gives a strike ratio of 1.43 here (its arm pushes through a contact differently
# from this one), so the damping ratio is 0.25 (1.48). Its rims (solimp 0.99 0.999 0.001 0.5
# 2, a sticking friction) keep the damping ratio's restitution, with the time constant of
# its other contacts, 0.02 s:
# at 0.0075 s a bounce lasts about two 1 ms steps and its restitution depends on where in a
# step the puck arrives (0.70 to 1.02 over the probe's cases, some bounces gaining energy);
# at 0.02 s it is resolved (0.70 to 0.80). A gripping rim (friction 1; the simulator's
# sticks, 1e4): the soft friction constraint lets the contact slip, so a bounce keeps ~0.84 of
# the tangential speed whatever the coefficient above ~0.5 (a fully sticking disc would keep
# 2/3). Damping ratios start from `dampratio_of_restitution` and are set by measurement.
PROFILES: dict[PhysicsProfile, PhysicsParams] = {
    PhysicsProfile.CHALLENGE: PhysicsParams(
        rim_timeconst_s=0.02, rim_dampratio=0.104, rim_friction=1.0,
        mallet_timeconst_s=0.02, mallet_dampratio=0.25,
        puck_damping_x=0.005, puck_damping_y=0.005,
    ),
    PhysicsProfile.REAL_TABLE: PhysicsParams(
        rim_timeconst_s=0.02, rim_dampratio=0.085, rim_friction=1.0,
        mallet_timeconst_s=0.02, mallet_dampratio=0.25,
        puck_damping_x=0.002125, puck_damping_y=0.002562,
    ),
}


def restitution_of_dampratio(dampratio: float) -> float:
    """A linear spring-damper's coefficient of restitution, exp(-pi z / sqrt(1 - z^2))."""
    return math.exp(-math.pi * dampratio / math.sqrt(1.0 - dampratio**2)) if dampratio < 1 else 0.0


def dampratio_of_restitution(restitution: float) -> float:
    """The inverse of `restitution_of_dampratio` for restitution in (0, 1)."""
    log_e = math.log(restitution)
    return -log_e / math.sqrt(math.pi**2 + log_e**2)


@dataclass(frozen=True)
class RandomizeConfig:
    """Per-episode domain randomisation around a profile: each factor is drawn uniformly
    from its (low, high) range and multiplies the profile's value (restitution factors act
    on the restitution the damping ratio gives)."""

    rim_restitution: tuple[float, float] = (0.93, 1.07)
    mallet_restitution: tuple[float, float] = (0.9, 1.1)
    rim_friction: tuple[float, float] = (0.8, 1.2)
    puck_damping: tuple[float, float] = (0.8, 1.2)
    puck_mass: tuple[float, float] = (0.9, 1.1)

    def __post_init__(self) -> None:
        for name, (low, high) in asdict(self).items():
            if not 0 < low <= high:
                raise ValueError(f"RandomizeConfig.{name} must be 0 < low <= high, got ({low}, {high})")


def randomized(params: PhysicsParams, config: RandomizeConfig, rng: np.random.Generator) -> PhysicsParams:
    """`params` with every randomised quantity drawn from `config`'s ranges (pure)."""
    def scaled_dampratio(dampratio: float, factor_range: tuple[float, float]) -> float:
        e = min(restitution_of_dampratio(dampratio) * rng.uniform(*factor_range), 0.999)
        return dampratio_of_restitution(e)

    damping = rng.uniform(*config.puck_damping)
    return replace(
        params,
        rim_dampratio=scaled_dampratio(params.rim_dampratio, config.rim_restitution),
        mallet_dampratio=scaled_dampratio(params.mallet_dampratio, config.mallet_restitution),
        rim_friction=params.rim_friction * rng.uniform(*config.rim_friction),
        puck_damping_x=params.puck_damping_x * damping,
        puck_damping_y=params.puck_damping_y * damping,
        puck_mass_kg=params.puck_mass_kg * rng.uniform(*config.puck_mass),
    )


class PhysicsWriter:
    """Writes `PhysicsParams` into a compiled scene model (its ids looked up once)."""

    def __init__(self, model: mujoco.MjModel) -> None:
        self.model = model
        self.rims = np.array([model.geom(n).id for n in C.RIM_GEOMS])
        self.mallets = np.array([model.geom(C.mallet_geom(r)).id for r in C.ROBOTS])
        self.puck_body = model.body(C.PUCK_BODY).id
        self.puck_dof = np.array([model.jnt_dofadr[model.joint(n).id] for n in C.PUCK_JOINTS[:2]])
        self.puck_inertia_per_kg = model.body_inertia[self.puck_body] / model.body_mass[self.puck_body]

    def write(self, params: PhysicsParams, data: mujoco.MjData) -> None:
        m = self.model
        m.geom_solref[self.rims] = (params.rim_timeconst_s, params.rim_dampratio)
        m.geom_solimp[self.rims] = params.rim_solimp
        m.geom_friction[self.rims, 0] = params.rim_friction
        m.geom_solref[self.mallets] = (params.mallet_timeconst_s, params.mallet_dampratio)
        m.geom_solimp[self.mallets] = params.mallet_solimp
        m.dof_damping[self.puck_dof] = (params.puck_damping_x, params.puck_damping_y)
        m.body_mass[self.puck_body] = params.puck_mass_kg
        m.body_inertia[self.puck_body] = self.puck_inertia_per_kg * params.puck_mass_kg
        mujoco.mj_setConst(m, data)  # the constraint solver's mass-dependent constants
