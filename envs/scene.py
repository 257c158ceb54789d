"""The compiled MuJoCo scene, with the table and the robots' bases placed from
`envs.constants.TableGeometry`, so the rims, the centre line and the bases follow the same
primitives as every bound of the game (the MJCF's own numbers are the defaults')."""

from __future__ import annotations

import mujoco

from envs import constants as C


def build_scene_model(geometry: C.TableGeometry | None = None) -> mujoco.MjModel:
    g = geometry or C.GEOMETRY
    spec = mujoco.MjSpec.from_file(str(C.SCENE_XML))
    t, h = g.rim_half_thickness, g.rim_half_height
    outer_x, outer_y = C.round_length(g.half_length + 2 * t), C.round_length(g.half_width + 2 * t)
    surface = spec.geom("table_surface")
    surface.size = [outer_x, outer_y, surface.size[2]]
    centre = spec.geom("centre_line")
    centre.size = [centre.size[0], g.half_width, centre.size[2]]
    for side, sign in (("left", 1.0), ("right", -1.0)):
        rim = spec.geom(f"rim_{side}")
        rim.size, rim.pos = [outer_x, t, h], [0.0, sign * C.round_length(g.half_width + t), h]
        # End rims: from the goal mouth's edge to the long rims' outer edge, at each end.
        half_span = C.round_length((outer_y - g.goal_half_width) / 2)
        for end, x_sign in (("home", -1.0), ("away", 1.0)):
            piece = spec.geom(f"rim_{end}_{side}")
            piece.size = [t, half_span, h]
            piece.pos = [x_sign * C.round_length(g.half_length + t), sign * C.round_length(g.goal_half_width + half_span), h]
    for robot in C.ROBOTS:
        spec.frame(f"{robot}_base_frame").pos = g.base_pos_world(robot)
    return spec.compile()
