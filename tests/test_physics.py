"""Physics sanity of the scene (damping, energy) and a Menagerie-style noise test; the
profiles' calibrated figures are in test_physics_profiles.py."""

import mujoco
import numpy as np
import pytest

from envs import constants as C

from conftest import ARMS_ASIDE, hold_commands, rest_serve


def test_sliding_puck_slows_down_as_its_damping_says(sim):
    sim.reset(rest_serve(-0.3, 0.0, 1.0, 0.0), arm_q=ARMS_ASIDE)
    for _ in range(50):  # 1 s
        sim.step(hold_commands(ARMS_ASIDE))
    # Linear damping b on mass m: v(t) = v0 exp(-b t / m) = exp(-0.005 / 0.01).
    assert sim.puck_vel_world[0] == pytest.approx(np.exp(-0.5), rel=0.01)
    assert sim.puck_vel_world[1] == pytest.approx(0.0, abs=1e-9)


def test_puck_kinetic_energy_never_grows_without_a_hit(sim):
    """Compared at instants without contact: mid-bounce, energy sits in the contact spring."""
    # A fast diagonal shot bouncing around the table, arms out of the way.
    sim.reset(rest_serve(-0.2, 0.1, 2.5, 1.7), arm_q=ARMS_ASIDE)
    energy_prev = 0.5 * 0.01 * np.sum(sim.puck_vel_world**2)
    bounces, compared = 0, 0
    for _ in range(250):
        vy_before = sim.puck_vel_world[1]
        result = sim.step(hold_commands(ARMS_ASIDE))
        if result.events.outcome is not None or result.events.hits:
            break  # the claim is about the puck on its own
        bounces += np.sign(vy_before) != np.sign(sim.puck_vel_world[1])
        if sim.data.ncon > 0:
            continue
        energy = 0.5 * 0.01 * np.sum(sim.puck_vel_world**2)
        assert energy <= energy_prev * (1 + 1e-9), (energy, energy_prev)
        energy_prev, compared = energy, compared + 1
    assert bounces >= 2 and compared > 100


def test_no_mujoco_warnings_over_ten_seconds_of_noisy_commands(sim):
    rng = np.random.default_rng(0)
    sim.reset(rest_serve(-0.4, 0.1, 1.5, -1.0))
    commands = hold_commands()
    for _ in range(500):
        noisy = commands.copy()
        noisy[:, 0] += rng.normal(0, 0.05, (2, C.N_JOINTS))
        noisy[:, 1] += rng.normal(0, 0.2, (2, C.N_JOINTS))
        result = sim.step(noisy)
        assert not result.events.blowup
        if result.events.outcome is not None:
            sim.reset(rest_serve(0.4, -0.1, -1.5, 1.0))
    for i in range(int(mujoco.mjtWarning.mjNWARNING)):
        assert sim.data.warning[i].number == 0, mujoco.mjtWarning(i).name
