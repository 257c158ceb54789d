"""Offscreen rendering of the scene, kept apart from the env.

MuJoCo picks its OpenGL backend from `MUJOCO_GL` when it is first imported; on a machine
without a display use EGL (Debian/Ubuntu packages `libegl1` + `libgl1-mesa-dri`, i.e. Mesa's
software or GPU EGL). `envs/__init__.py` sets `MUJOCO_GL=egl` unless the user chose one.
"""

from __future__ import annotations

import mujoco
import numpy as np

from envs.constants import VIDEO_CAMERAS


def max_render_size(model: mujoco.MjModel) -> tuple[int, int]:
    """(width, height) of the scene's offscreen buffer: the largest frame it renders."""
    return int(model.vis.global_.offwidth), int(model.vis.global_.offheight)


class SceneRenderer:
    """RGB frames of the scene from one of its video cameras (`VIDEO_CAMERAS`)."""

    def __init__(self, model: mujoco.MjModel, width: int = 1280, height: int = 720,
                 camera: str = VIDEO_CAMERAS[0]) -> None:
        if camera not in VIDEO_CAMERAS:
            raise ValueError(f"camera must be one of {VIDEO_CAMERAS}, got {camera!r}")
        max_w, max_h = max_render_size(model)
        if not (0 < width <= max_w and 0 < height <= max_h):
            raise ValueError(f"render size must be within {max_w} x {max_h}, got {width} x {height}")
        self._renderer = mujoco.Renderer(model, height=height, width=width)
        self._camera = camera
        # Group 3 holds the collision geoms (puck, mallets, rims), which double as visuals;
        # the arms' links (group 2) are drawn by default.
        self._option = mujoco.MjvOption()
        self._option.geomgroup[3] = 1
        # Shadows and reflections cost most of a software (llvmpipe) frame and show little.
        scene = self._renderer.scene
        scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
        scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0

    def render(self, data: mujoco.MjData) -> np.ndarray:
        self._renderer.update_scene(data, camera=self._camera, scene_option=self._option)
        return self._renderer.render()

    def close(self) -> None:
        self._renderer.close()


def rendering_available() -> tuple[bool, str]:
    """Whether an offscreen GL context can be made here, and why not if it cannot."""
    try:
        model = mujoco.MjModel.from_xml_string("<mujoco><worldbody/></mujoco>")
        renderer = mujoco.Renderer(model, height=8, width=8)
        renderer.close()
        return True, ""
    except Exception as error:  # noqa: BLE001 - any GL failure means "not here"
        return False, f"{type(error).__name__}: {error}"
