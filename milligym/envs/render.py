"""Side view of the robot on its course, drawn with Pillow (no display needed)."""

from __future__ import annotations

import os
import sys
from typing import Any

import numpy as np
from PIL import Image, ImageDraw

WIDTH, HEIGHT = 640, 240
PX_PER_MM = 14.0  # same scale on both axes
GROUND_ROW = 190  # pixel row of z = 0
LEG_LENGTH_MM = 2.0  # drawn leg length (the lumped model has no leg geometry)
COLOURS = {
    "sky": (246, 248, 252),
    "ground": (150, 120, 90),
    "metal": (150, 160, 175),
    "obstacle": (110, 80, 60),
    "body": (40, 90, 160),
    "leg": (30, 30, 30),
    "goal": (40, 160, 60),
    "text": (20, 20, 20),
    "foot": (200, 60, 40),
}


#: matplotlib backends that draw to files or memory only
NON_INTERACTIVE_BACKENDS = frozenset({"agg", "cairo", "pdf", "pgf", "ps", "svg", "template"})


class Renderer:
    """Draws one lane of a :class:`~milligym.envs.task.GaitTask` as an RGB array."""

    def __init__(self, width: int = WIDTH, height: int = HEIGHT) -> None:
        self.width, self.height = width, height
        self._figure = None

    def draw(self, task, lane: int, info: dict[str, Any]) -> np.ndarray:
        sim = task.sim
        robot = task.lane_robots[lane]
        y0 = task.start_y[lane]
        com_y_m, com_z_m = sim.com_position_m()[lane]
        com_y = (com_y_m - y0) * 1e3
        com_z = com_z_m * 1e3
        foot_y_m, foot_z_m = sim.foot_position_m(lane)
        foot_y = (foot_y_m - y0) * 1e3
        foot_z = foot_z_m * 1e3
        view_left = com_y - 0.35 * self.width / PX_PER_MM

        def px(y_mm: float, z_mm: float) -> tuple[float, float]:
            return ((y_mm - view_left) * PX_PER_MM, GROUND_ROW - z_mm * PX_PER_MM)

        image = Image.new("RGB", (self.width, self.height), COLOURS["sky"])
        draw = ImageDraw.Draw(image)
        terrain = sim.terrains[lane]
        n_seg = len(terrain.height_m)
        for k in range(n_seg):
            a = -1e3 if k == 0 else (terrain.start_m[k - 1] - y0) * 1e3
            b = 1e3 if k + 1 >= n_seg else (terrain.start_m[k] - y0) * 1e3
            h = terrain.height_m[k] * 1e3
            surf = terrain.surfaces[terrain.surface_index[k]].name
            colour = COLOURS["metal"] if surf == "metal" else COLOURS["ground"]
            if h > 0.3:
                colour = COLOURS["obstacle"]
            x0, y_top = px(a, h)
            x1, _ = px(b, h)
            if x1 < 0 or x0 > self.width:
                continue
            draw.rectangle([max(x0, -1), y_top, min(x1, self.width + 1), self.height], fill=colour)
        goal_x, _ = px(task.courses[lane].goal_m * 1e3, 0.0)
        if 0 <= goal_x <= self.width:
            draw.line([goal_x, 20, goal_x, GROUND_ROW], fill=COLOURS["goal"], width=3)
        # body: a box of the robot's length and height above the legs
        half = 0.5 * robot.body_length_m * 1e3
        bottom = com_z + LEG_LENGTH_MM
        top = bottom + robot.body_height_m * 1e3
        bx0, by1 = px(com_y - half, bottom)
        bx1, by0 = px(com_y + half, top)
        draw.rectangle([bx0, by0, bx1, by1], fill=COLOURS["body"])
        # two legs from the body bottom to the (common) foot position, offset in y
        for offset in (-0.6 * half, 0.6 * half):
            hip = px(com_y + offset, bottom)
            foot = px(foot_y + offset, foot_z)
            draw.line([hip, foot], fill=COLOURS["leg"], width=3)
            draw.ellipse([foot[0] - 3, foot[1] - 3, foot[0] + 3, foot[1] + 3], fill=COLOURS["foot"])
        hud = (
            f"t {sim.time_s()[lane]:5.2f} s   f {info.get('frequency_hz', 0.0):6.1f} Hz   "
            f"V {info.get('voltage_v', 0.0):5.1f} V   gait {info.get('gait', '-')}\n"
            f"progress {com_y:6.1f} / {task.courses[lane].goal_m * 1e3:.0f} mm   "
            f"energy {task.energy_total[lane] * 1e3:7.2f} mJ   course {task.courses[lane].name}"
        )
        draw.multiline_text((8, 6), hud, fill=COLOURS["text"])
        return np.asarray(image, dtype=np.uint8)

    @staticmethod
    def check_display() -> None:
        """Raise ``RuntimeError`` if ``render_mode="human"`` could show nothing: no
        display (Linux without ``DISPLAY`` / ``WAYLAND_DISPLAY``) or a non-interactive
        matplotlib backend (frames would be drawn and silently thrown away)."""
        headless = sys.platform.startswith("linux") and not (
            os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
        )
        import matplotlib

        backend = matplotlib.get_backend().lower()
        batch_only = backend in NON_INTERACTIVE_BACKENDS or backend.startswith("module://")
        if headless or batch_only:
            why = (
                "no display (DISPLAY and WAYLAND_DISPLAY are unset)"
                if headless
                else (f"matplotlib's backend {backend!r} cannot open a window")
            )
            raise RuntimeError(
                f"render_mode='human' needs a window, but there is {why}; use "
                "render_mode='rgb_array' (frames as arrays, e.g. with "
                "gymnasium.wrappers.RecordVideo) or run where a display is available"
            )

    def show(self, frame: np.ndarray) -> None:
        """Display a frame in a window (``render_mode="human"``; needs a display)."""
        import matplotlib.pyplot as plt

        if self._figure is None:
            plt.ion()
            self._figure = plt.figure(figsize=(self.width / 100, self.height / 100))
            self._axes_image = plt.imshow(frame)
            plt.axis("off")
        else:
            self._axes_image.set_data(frame)
        self._figure.canvas.draw_idle()
        plt.pause(0.001)

    def close(self) -> None:
        if self._figure is not None:
            import matplotlib.pyplot as plt

            plt.close(self._figure)
            self._figure = None
