"""The flat-SAC learner's config: SAC as TSAC with beta fixed at 1 (in the thesis code's form).

With beta = 1 every step draws a fresh action and the code form's target is
y = r + gamma (1 - done) [Q'(s', a') - alpha log pi(a'|s')] for one a' ~ pi(.|s'): exactly
SAC's (Haarnoja et al. 2018), so
the flat baseline of thesis Fig. 4.5 runs through the same (tested, optimised) update with
the same networks, learning rates and budget. The action is a joint-velocity direction in
[-1, 1]^7 that ATACOM projects onto its tangent space (`agents.flat_sac.agent`).
"""

from __future__ import annotations

from dataclasses import fields

from agents.tsac.config import TsacConfig, TsacForm
from envs import constants as C


def flat_sac_config(**overrides) -> TsacConfig:
    """A `TsacConfig` for flat SAC over 7-D joint actions; `overrides` set any other field."""
    fixed = {"fixed_beta": 1.0, "mc_samples": 1, "form": TsacForm.CODE}
    clash = sorted(set(fixed) & set(overrides))
    if clash:
        raise ValueError(f"flat SAC fixes {clash}: beta = 1 in the code form makes the TSAC target SAC's")
    known = {f.name for f in fields(TsacConfig)}
    unknown = sorted(set(overrides) - known)
    if unknown:
        raise ValueError(f"unknown TsacConfig fields {unknown}")
    settings = {
        "option_low": (-1.0,) * C.N_JOINTS,
        "option_high": (1.0,) * C.N_JOINTS,
        "target_entropy": -float(C.N_JOINTS),
        **fixed,
        **overrides,
    }
    return TsacConfig(**settings)
