"""Measurements of the table's physics in the sim itself, with no agents: rim bounces, mallet
strikes, free flight and straight shots at the goal, each staged by setting the puck's state
directly and (for strikes) driving one mallet along a scripted joint trajectory.

The figures are those the 2023 challenge simulator and the identified real table are
described by (shared/DESIGN.md): the share of the normal and of the tangential speed a rim
bounce keeps, the puck-out / mallet-in speed ratio of a strike at a resting puck, and the
free-flight speed decay per second along x and y. `benchmarks/physics_fidelity.py` prints
them; the tests check the profiles with a short version of the same cases.

Contacts are read at 1 ms: the sim keeps the puck's state after every substep.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from statistics import median

import mujoco
import numpy as np

from envs import constants as C
from envs.frames import position_robot_to_world, position_world_to_robot
from envs.serve import Serve
from envs.sim import AirHockeySim

#: Both arms turned aside (q1 = 0.6 rad), out of the way of a puck in the middle of the table.
ARMS_ASIDE_Q = np.tile(C.Q_HOME + np.array([0.6, 0, 0, 0, 0, 0, 0]), (2, 1))
RIM_SPEEDS_M_S = (1.0, 2.0, 3.0)
RIM_INCIDENCES_DEG = (30.0, 60.0, 90.0)
"""Angle between the puck's path and the rim: 90 is head-on."""
STRIKE_SPEEDS_M_S = (0.5, 1.0, 1.5)


def _hold(arm_q: np.ndarray) -> np.ndarray:
    commands = np.zeros((2, 2, C.N_JOINTS))
    commands[:, 0] = arm_q
    return commands


def _serve(pos_world, vel_world) -> Serve:
    side = "home" if pos_world[0] < 0 else "away"
    return Serve(side, np.asarray(pos_world, dtype=float), np.asarray(vel_world, dtype=float))


# --------------------------------------------------------------------------- rim bounces
@dataclass(frozen=True)
class RimBounce:
    speed_m_s: float
    incidence_deg: float
    normal_restitution: float
    """Normal speed after / before."""
    tangential_ratio: float
    """Tangential speed after / before (NaN head-on)."""
    spin_after_rad_s: float
    """The puck's yaw rate after the bounce."""


def rim_bounce(sim: AirHockeySim, speed_m_s: float, incidence_deg: float) -> RimBounce:
    """Send the puck at the +y long rim, at x = 0, and read its velocity at the last
    substep before it touches and the first after it leaves."""
    g = C.GEOMETRY
    theta = math.radians(incidence_deg)
    y_touch = g.half_width - g.puck_radius  # the puck's centre when it touches the rim
    run_up = 0.05
    vel = np.array([speed_m_s * math.cos(theta), speed_m_s * math.sin(theta)])
    start = np.array([-run_up / math.tan(theta) if incidence_deg < 90.0 else 0.0, y_touch - run_up])
    sim.reset(_serve(start, vel), arm_q=ARMS_ASIDE_Q)
    hold = _hold(ARMS_ASIDE_Q)
    rows = [np.concatenate([start, [0.0], vel, [0.0]])]
    for _ in range(int(1.0 / C.CONTROL_DT_S)):
        sim.step(hold)
        rows.append(sim.substep_puck_states())
        if rows[-1][-1, 4] < 0 and rows[-1][-1, 1] < y_touch - 0.01:
            break
    states = np.vstack(rows)
    touching = states[:, 1] > y_touch
    first = int(np.argmax(touching))
    if not touching.any():
        raise RuntimeError(f"the puck never reached the rim ({speed_m_s} m/s, {incidence_deg} deg)")
    after = first + int(np.argmax(~touching[first:]))
    before_v, after_v = states[first - 1, 3:6], states[after, 3:6]
    tangential = after_v[0] / before_v[0] if incidence_deg < 90.0 else float("nan")
    return RimBounce(speed_m_s, incidence_deg, float(-after_v[1] / before_v[1]), float(tangential),
                     float(after_v[2]))


# --------------------------------------------------------------------------- strikes
@dataclass(frozen=True)
class Strike:
    commanded_m_s: float
    mallet_speed_m_s: float
    """The home mallet's speed at the substep before it first touched the puck (the sim's
    `Contact`)."""
    puck_speed_m_s: float
    """The puck's speed when it left the mallet (its largest in the 0.1 s after the touch)."""

    @property
    def out_in_ratio(self) -> float:
        return self.puck_speed_m_s / self.mallet_speed_m_s


def _arm_pose_reaching(model: mujoco.MjModel, ee_robot: np.ndarray) -> np.ndarray:
    """Home arm joints that put its end-effector at `ee_robot` (robot frame): damped least
    squares on MuJoCo's own site Jacobian, from the home pose."""
    data, jac = mujoco.MjData(model), np.zeros((3, model.nv))
    qpos = np.array([model.jnt_qposadr[model.joint(n).id] for n in C.joint_names("home")])
    dofs = np.array([model.jnt_dofadr[model.joint(n).id] for n in C.joint_names("home")])
    site = model.site(C.ee_site("home")).id
    target = ee_robot + C.BASE_POS_WORLD["home"]
    q = C.Q_HOME.copy()
    for _ in range(50):
        data.qpos[qpos] = q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        mujoco.mj_jacSite(model, data, jac, None, site)
        j = jac[:, dofs]
        q = q + j.T @ np.linalg.solve(j @ j.T + 1e-6 * np.eye(3), target - data.site_xpos[site])
    return q


STRIKE_RADIUS_M = 1.05
"""The end-effector's distance from the base axis in a strike: joint 1's speed limit (1.48
rad/s) then allows up to 1.55 m/s."""


def mallet_strike(sim: AirHockeySim, speed_m_s: float, accel_rad_s2: float = 10.0) -> Strike:
    """The home arm, reaching `STRIKE_RADIUS_M` out at the table height, swings about its
    first joint alone (a scripted joint trajectory within the joint limits: a run-up at
    `accel_rad_s2`, a constant rate through the strike, a stop), so the mallet crosses a
    resting puck on its circle at `speed_m_s`; the other arm stands aside."""
    g = C.GEOMETRY
    rate = speed_m_s / STRIKE_RADIUS_M
    if rate > C.Q_DOT_MAX[0]:
        raise ValueError(f"{speed_m_s} m/s needs joint 1 at {rate:.2f} rad/s, over its limit {C.Q_DOT_MAX[0]:.2f}")
    arm = _arm_pose_reaching(sim.model, np.array([STRIKE_RADIUS_M, 0.0, g.ee_z_desired]))
    run_up_rad, cruise_rad = rate**2 / (2 * accel_rad_s2), 0.05
    contact_angle = 0.0
    puck_angle = contact_angle + (g.mallet_radius + g.puck_radius) / STRIKE_RADIUS_M
    base = C.BASE_POS_WORLD["home"]
    puck_world = base[:2] + STRIKE_RADIUS_M * np.array([math.cos(puck_angle), math.sin(puck_angle)])
    start_angle = contact_angle - run_up_rad - cruise_rad
    arm_q = np.stack([arm + np.eye(C.N_JOINTS)[0] * start_angle, ARMS_ASIDE_Q[1]])
    sim.reset(_serve(puck_world, (0.0, 0.0)), arm_q=arm_q)
    t_accel = rate / accel_rad_s2
    t_brake = t_accel + (cruise_rad + 0.1) / rate

    def joint1(t: float) -> tuple[float, float]:  # angle from the start and rate
        if t < t_accel:
            return 0.5 * accel_rad_s2 * t * t, accel_rad_s2 * t
        if t < t_brake:
            return run_up_rad + rate * (t - t_accel), rate
        tb = min(t - t_brake, rate / accel_rad_s2)
        return run_up_rad + rate * (t_brake - t_accel) + rate * tb - 0.5 * accel_rad_s2 * tb * tb, rate - accel_rad_s2 * tb

    commands = _hold(arm_q)
    puck_rows, contact = [], None
    for k in range(1, int((t_brake + 0.2) / C.CONTROL_DT_S)):
        angle, angle_rate = joint1(k * C.CONTROL_DT_S)
        commands[0, 0, 0], commands[0, 1, 0] = start_angle + angle, angle_rate
        result = sim.step(commands)
        if contact is None and result.events.contacts:
            contact, first = result.events.contacts[0], len(puck_rows) * C.SUBSTEPS
        puck_rows.append(sim.substep_puck_states())
    if contact is None:
        raise RuntimeError(f"the mallet never reached the puck ({speed_m_s} m/s)")
    puck = np.vstack(puck_rows)
    out = float(np.hypot(puck[first : first + 120, 3], puck[first : first + 120, 4]).max())
    return Strike(speed_m_s, math.hypot(*contact.mallet_vel_world), out)


# --------------------------------------------------------------------------- free flight
def free_flight_decay(sim: AirHockeySim, axis: int, speed_m_s: float = 1.0, duration_s: float = 0.4) -> float:
    """The puck's speed decay per second along world `axis` (0: x, 1: y): -ln(v1/v0)/t."""
    start, vel = np.zeros(2), np.zeros(2)
    start[axis], vel[axis] = -0.2 if axis == 0 else -0.3, speed_m_s
    sim.reset(_serve(start, vel), arm_q=ARMS_ASIDE_Q)
    hold = _hold(ARMS_ASIDE_Q)
    steps = int(round(duration_s / C.CONTROL_DT_S))
    for _ in range(steps):
        sim.step(hold)
    return float(-math.log(sim.puck_vel_world[axis] / speed_m_s) / (steps * C.CONTROL_DT_S))


# --------------------------------------------------------------------------- shot reach
SHOT_STARTS_X_ROBOT = (0.81, 1.06, 1.31)
"""Where a straight shot starts, home's frame (m): the REST serve's x range and its middle."""
SHOT_SPEEDS_M_S = (0.6, 0.95, 1.5, 2.1)
"""From slow, through the learned agents' median strike (~0.95), to the baseline's (~2.1)."""


@dataclass(frozen=True)
class ShotReach:
    start_x_robot: float
    speed_m_s: float
    arrival_speed_m_s: float | None
    """The puck's speed when its edge reaches the opponent's end line (its centre then
    0.03 m short of scoring); None where it stops short."""
    stop_x_robot: float | None
    """Where it came to rest (home's frame, m); None where it arrived."""


def shot_reach(sim: AirHockeySim, start_x_robot: float, speed_m_s: float, max_s: float = 20.0) -> ShotReach:
    """Send the puck from `start_x_robot` on home's axis straight at the opponent's goal at
    `speed_m_s`, the arms aside: does it get there, and how fast? (With free-flight decay c
    per second a puck loses c m/s per metre it travels.)"""
    g = C.GEOMETRY
    if not speed_m_s > 0.0:
        raise ValueError(f"a shot needs a positive speed, got {speed_m_s}")
    if not g.own_end_x_robot + g.puck_radius <= start_x_robot < g.centre_x_robot:
        raise ValueError(f"a shot starts in home's half, x in [{g.own_end_x_robot + g.puck_radius:.3f}, "
                         f"{g.centre_x_robot}) m, got {start_x_robot}")
    start = position_robot_to_world(np.array([start_x_robot, 0.0]), "home")
    sim.reset(_serve(start, (speed_m_s, 0.0)), arm_q=ARMS_ASIDE_Q)
    hold = _hold(ARMS_ASIDE_Q)
    arrival_x_world = g.half_length - g.puck_radius
    for _ in range(int(max_s / C.CONTROL_DT_S)):
        sim.step(hold)
        if sim.puck_pos_world[0] >= arrival_x_world:
            return ShotReach(start_x_robot, speed_m_s, float(sim.puck_vel_world[0]), None)
        if np.hypot(*sim.puck_vel_world) < 0.005:  # 0.01 m of travel left at c = 0.5
            break
    return ShotReach(start_x_robot, speed_m_s, None, float(position_world_to_robot(sim.puck_pos_world, "home")[0]))


def shot_reaches(sim: AirHockeySim, starts=SHOT_STARTS_X_ROBOT, speeds=SHOT_SPEEDS_M_S) -> tuple[ShotReach, ...]:
    return tuple(shot_reach(sim, x, v) for x in starts for v in speeds)


# --------------------------------------------------------------------------- report
@dataclass(frozen=True)
class FidelityReport:
    rim: tuple[RimBounce, ...]
    strikes: tuple[Strike, ...]
    decay_x_per_s: float
    decay_y_per_s: float

    @property
    def rim_normal_restitution(self) -> float:
        return median(b.normal_restitution for b in self.rim)

    @property
    def rim_tangential_ratio(self) -> float:
        return median(b.tangential_ratio for b in self.rim if not math.isnan(b.tangential_ratio))

    @property
    def mallet_out_in_ratio(self) -> float:
        return median(s.out_in_ratio for s in self.strikes)

    def summary(self) -> dict[str, float]:
        """The medians over the cases, under the keys the benchmark's --json gives."""
        return {
            "rim_normal_restitution": self.rim_normal_restitution,
            "rim_tangential_ratio": self.rim_tangential_ratio,
            "mallet_out_in_ratio": self.mallet_out_in_ratio,
            "decay_x_per_s": self.decay_x_per_s,
            "decay_y_per_s": self.decay_y_per_s,
        }

    def to_json(self) -> dict:
        return {**self.summary(),
                "rim_cases": [asdict(b) for b in self.rim],
                "strike_cases": [{**asdict(s), "out_in_ratio": s.out_in_ratio} for s in self.strikes]}


def measure(sim: AirHockeySim, rim_speeds=RIM_SPEEDS_M_S, rim_incidences=RIM_INCIDENCES_DEG,
            strike_speeds=STRIKE_SPEEDS_M_S) -> FidelityReport:
    """Every case on `sim` (its current physics); the sim is left mid-episode."""
    rim = tuple(rim_bounce(sim, v, a) for v in rim_speeds for a in rim_incidences)
    strikes = tuple(mallet_strike(sim, v) for v in strike_speeds)
    return FidelityReport(rim, strikes, free_flight_decay(sim, 0), free_flight_decay(sim, 1))
