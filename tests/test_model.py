"""The MJCF model agrees with the facts of DESIGN.md."""

import mujoco
import numpy as np
import pytest

from envs import constants as C
from envs.frames import position_world_to_robot

LINK_MASSES = [8.2405, 6.3579, 4.0428, 3.6422, 2.5809, 2.7606, 1.2854]
DAMPING = [0.330, 0.212, 0.1, 0.219, 0.186, 0.1, 0.1]
TORQUE_LIMITS = [320, 320, 176, 176, 110, 40, 40]
KP = [1500, 1500, 1200, 1200, 1000, 1000, 500]
KD = [60, 80, 60, 30, 10, 1, 0.5]


@pytest.fixture(scope="module")
def model():
    return mujoco.MjModel.from_xml_path(str(C.SCENE_XML))


@pytest.mark.parametrize("robot", C.ROBOTS)
def test_arm_masses_limits_damping_gains(model, robot):
    for i in range(C.N_JOINTS):
        assert model.body(f"{robot}/link{i + 1}").mass[0] == pytest.approx(LINK_MASSES[i])
        joint = model.joint(C.joint_names(robot)[i])
        assert joint.range == pytest.approx([-C.Q_MAX[i], C.Q_MAX[i]])
        assert model.dof_damping[joint.dofadr[0]] == pytest.approx(DAMPING[i])
        assert model.jnt_actfrcrange[joint.id] == pytest.approx([-TORQUE_LIMITS[i], TORQUE_LIMITS[i]])
        assert model.jnt_actgravcomp[joint.id]
        assert model.actuator(C.position_actuator_names(robot)[i]).gainprm[0] == pytest.approx(KP[i])
        assert model.actuator(C.velocity_actuator_names(robot)[i]).gainprm[0] == pytest.approx(KD[i])
    assert model.body(f"{robot}/ee").mass[0] == pytest.approx(0.1)
    assert model.body(f"{robot}/mallet").mass[0] == pytest.approx(0.283)
    assert model.geom(C.mallet_geom(robot)).size[:2] == pytest.approx([C.MALLET_RADIUS, 0.03])


def test_puck_and_table_facts(model):
    puck = model.body(C.PUCK_BODY)
    assert puck.mass[0] == pytest.approx(0.01)
    assert puck.inertia == pytest.approx([2.5e-6, 2.5e-6, 5e-6])
    assert model.geom(C.PUCK_GEOM).size[0] == pytest.approx(C.PUCK_RADIUS)
    damping = [model.dof_damping[model.joint(j).dofadr[0]] for j in C.PUCK_JOINTS]
    assert damping == pytest.approx([0.005, 0.005, 2e-6])
    # Inner rim edges make the 1.948 x 1.038 m play area and a 0.25 m goal mouth.
    side = model.geom("rim_left")
    assert side.pos[1] - side.size[1] == pytest.approx(C.TABLE_HALF_WIDTH)
    end = model.geom("rim_away_left")
    assert end.pos[0] - end.size[0] == pytest.approx(C.TABLE_HALF_LENGTH)
    assert end.pos[1] - end.size[1] == pytest.approx(C.GOAL_HALF_WIDTH)


def test_only_puck_rims_and_mallets_collide(model):
    def can_collide(a, b):
        return bool(model.geom_contype[a] & model.geom_conaffinity[b]) or bool(
            model.geom_contype[b] & model.geom_conaffinity[a]
        )

    puck = model.geom(C.PUCK_GEOM).id
    colliding = {
        (model.geom(a).name, model.geom(b).name)
        for a in range(model.ngeom)
        for b in range(a + 1, model.ngeom)
        if can_collide(a, b)
    }
    expected_partners = {"rim_left", "rim_right", "rim_home_left", "rim_home_right",
                         "rim_away_left", "rim_away_right", "home/mallet", "away/mallet"}
    assert all(C.PUCK_GEOM in pair for pair in colliding), colliding
    assert {a if b == C.PUCK_GEOM else b for a, b in colliding} == expected_partners
    assert puck >= 0


def test_names_in_constants_exist(model):
    for robot in C.ROBOTS:
        for name in C.joint_names(robot) + C.universal_joint_names(robot):
            model.joint(name)
        for names in (C.position_actuator_names, C.velocity_actuator_names,
                      C.feedforward_actuator_names, C.universal_actuator_names):
            for name in names(robot):
                model.actuator(name)
        for site in (C.ee_site, C.elbow_site, C.wrist_site):
            model.site(site(robot))
        model.sensor(C.mallet_touch_sensor(robot))
    for camera in C.VIDEO_CAMERAS:
        model.camera(camera)


def test_home_keyframe_puts_both_end_effectors_at_table_height(model):
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    for robot in C.ROBOTS:
        ee = position_world_to_robot(data.site_xpos[model.site(C.ee_site(robot)).id], robot)
        assert ee == pytest.approx([0.65, 0.0, C.EE_Z_DESIRED], abs=1e-3)
        # The mallet hangs vertically although the rod is tilted.
        mallet_z_axis = data.xmat[model.body(f"{robot}/mallet").id].reshape(3, 3)[:, 2]
        assert mallet_z_axis == pytest.approx([0, 0, -1], abs=1e-6)
    assert data.qpos[model.jnt_qposadr[model.joint(C.joint_names("home")[0]).id]:][:7] == pytest.approx(C.Q_HOME)


def test_bases_are_placed_as_in_design(model):
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    for robot in C.ROBOTS:
        body = model.body(f"{robot}/base").id
        assert data.xpos[body] == pytest.approx(C.BASE_POS_WORLD[robot])
    away_rot = data.xmat[model.body("away/base").id].reshape(3, 3)
    assert away_rot == pytest.approx(np.diag([-1.0, -1.0, 1.0]), abs=1e-9)
