"""The game's geometry comes from a few primitives (`envs.constants.TableGeometry`): the
default derives exactly the reference numbers, and a changed table moves every derived bound,
the configs' defaults and the compiled scene with it."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from agents.tsac import TsacConfig
from controllers.atacom import AtacomConfig
from envs import constants as C
from envs.rewards import RewardConfig
from envs.scene import build_scene_model
from envs.serve import ServeConfig
from league.curriculum import CurriculumConfig


def test_the_default_geometry_derives_the_reference_numbers_exactly():
    g = C.GEOMETRY
    assert (g.ee_x_min, g.ee_y_abs_max, g.ee_z_desired) == (0.58415, 0.47085, 0.1645)  # DESIGN.md "Rules"
    assert (g.option_low, g.option_high) == ((0.61, -0.45), (1.31, 0.45))  # thesis code's option box
    assert (g.own_end_x_robot, g.centre_x_robot, g.opponent_end_x_robot) == (0.536, 1.51, 2.484)
    assert (C.EE_X_MIN, C.EE_Y_ABS_MAX, C.EE_Z_DESIRED) == (g.ee_x_min, g.ee_y_abs_max, g.ee_z_desired)
    assert RewardConfig().own_zone_x_robot == 0.71 and RewardConfig().line_x_robot == 1.81
    assert ServeConfig().x_range_robot == (0.81, 1.31) and ServeConfig().launch_x_range_robot == (1.7, 2.2)
    assert CurriculumConfig().lines_x_robot == (1.81, 1.96, 2.11, 2.26, 2.41)


BIGGER = replace(C.GEOMETRY, half_length=1.2, half_width=0.65, goal_half_width=0.15, base_x=1.8,
                 table_height_robot=0.12, mallet_radius=0.05)


def test_a_bigger_table_moves_every_derived_bound(monkeypatch):
    g = BIGGER
    monkeypatch.setattr(C, "GEOMETRY", g)
    # End-effector box: the mallet's edge at its own end rim and at the long rims.
    assert g.ee_x_min - g.mallet_radius == pytest.approx(g.base_x - g.half_length)
    assert g.ee_y_abs_max + g.mallet_radius == pytest.approx(g.half_width)
    assert g.ee_z_desired == pytest.approx(0.12 + 0.0645)
    # The option box keeps its margins inside the new table, for ATACOM and TSAC alike.
    low, high = TsacConfig().option_low, TsacConfig().option_high
    assert low == pytest.approx((g.base_x - g.half_length + 0.074, -(g.half_width - 0.069)))
    assert high == pytest.approx((g.base_x - 0.2, g.half_width - 0.069))
    atacom = AtacomConfig()
    assert atacom.option_x_range == pytest.approx((low[0], high[0])) and atacom.option_y_abs_max == pytest.approx(high[1])
    # Zones and lines, robot frame: the own zone and the serve in the own half, the
    # curriculum lines in the opponent's half before its end line.
    assert g.own_end_x_robot < RewardConfig().own_zone_x_robot < g.centre_x_robot
    assert RewardConfig().own_zone_x_robot == pytest.approx(g.base_x - 0.8)
    x0, x1 = ServeConfig().x_range_robot
    assert (x0, x1) == pytest.approx((g.base_x - 0.7, g.base_x - 0.2))
    lines = CurriculumConfig().lines_x_robot
    assert lines == pytest.approx(tuple(g.base_x + d for d in (0.3, 0.45, 0.6, 0.75, 0.9)))
    assert all(g.centre_x_robot < x < g.opponent_end_x_robot for x in lines)
    assert CurriculumConfig().fixed_line_x_robot == pytest.approx(g.base_x + 0.6)


def test_the_scene_is_built_from_the_geometry():
    model = build_scene_model(BIGGER)
    g = BIGGER

    def inner_edge(name, axis):
        i = model.geom(name).id
        return abs(model.geom_pos[i][axis]) - model.geom_size[i][axis]

    assert inner_edge("rim_left", 1) == pytest.approx(g.half_width)
    assert inner_edge("rim_away_left", 0) == pytest.approx(g.half_length)
    # The goal mouth: the end rims' pieces stop at |y| = goal half width.
    i = model.geom("rim_home_right").id
    assert abs(model.geom_pos[i][1]) - model.geom_size[i][1] == pytest.approx(g.goal_half_width)
    for robot in C.ROBOTS:  # the bases stand where the geometry puts them
        assert np.allclose(model.body_pos[model.body(f"{robot}/base").id], g.base_pos_world(robot))
