"""Top-down pictures of the hospital: walls, path, robot, pedestrians, lidar rays, costmap inset.

Drawn with Pillow straight from the arrays (about a millisecond a frame), so environments can
render every step; `save_animation` writes a list of frames as GIF or MP4.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

from nav_core.errors import ConfigError
from nav_core.maps import GridMap

__all__ = ["draw_scene", "map_image", "save_animation"]

WALL = (40, 44, 52)
FREE = (246, 246, 242)
UNKNOWN = (200, 200, 200)
PATH = (70, 130, 230)
ROBOT = (220, 60, 50)
PERSON = (60, 160, 90)
RAY = (250, 170, 60)
GOAL = (150, 60, 200)


def map_image(grid_map: GridMap, scale: int = 1) -> Image.Image:
    """The map as an RGB image, north up (row 0 of the image is the top of the map)."""
    occ = grid_map.occupancy[::-1]  # OccupancyGrid row 0 is the bottom
    rgb = np.empty((*occ.shape, 3), np.uint8)
    rgb[:] = FREE
    rgb[occ >= 50] = WALL
    rgb[occ < 0] = UNKNOWN
    img = Image.fromarray(rgb)
    if scale != 1:
        img = img.resize((img.width * scale, img.height * scale), Image.NEAREST)
    return img


def draw_scene(
    grid_map: GridMap,
    *,
    robot_pose: Sequence[float] | None = None,
    robot_radius: float = 0.25,
    pedestrians: np.ndarray | None = None,
    pedestrian_radius: float = 0.25,
    path: np.ndarray | None = None,
    goal: Sequence[float] | None = None,
    waypoint: Sequence[float] | None = None,
    scan: np.ndarray | None = None,
    scan_angles: tuple[float, float, float] | None = None,
    costmap: np.ndarray | None = None,
    mode: str | None = None,
    scale: int = 1,
    background: Image.Image | None = None,
) -> np.ndarray:
    """Renders one frame as an ``(H, W, 3)`` uint8 array.

    `scan` is drawn as rays from the robot (every 4th beam); `costmap` as an inset in the top
    right corner, heading up; `mode` ("policy", "safe", "backoff") colours the robot's outline.
    """
    img = (background or map_image(grid_map, scale)).copy()
    draw = ImageDraw.Draw(img)
    res = grid_map.resolution / scale
    ox, oy, _ = grid_map.origin
    h = img.height

    def px(x: float, y: float) -> tuple[float, float]:
        return ((x - ox) / res, h - (y - oy) / res)

    def disc(x: float, y: float, r: float, fill: tuple[int, int, int], outline=None) -> None:
        cx, cy = px(x, y)
        rr = r / res
        draw.ellipse((cx - rr, cy - rr, cx + rr, cy + rr), fill=fill, outline=outline, width=2)

    if path is not None and len(path) > 1:
        draw.line([px(float(x), float(y)) for x, y in path], fill=PATH, width=max(1, scale))
    if goal is not None:
        disc(float(goal[0]), float(goal[1]), 0.2, GOAL)
    if waypoint is not None:
        disc(float(waypoint[0]), float(waypoint[1]), 0.12, PATH)
    if robot_pose is not None:
        x, y, th = (float(v) for v in robot_pose)
        if scan is not None and scan_angles is not None:
            a0, inc, rmax = scan_angles
            for k in range(0, len(scan), 4):
                r = float(scan[k])
                end = min(r, rmax) if np.isfinite(r) else rmax
                a = th + a0 + k * inc
                color = RAY if np.isfinite(r) else (235, 225, 200)
                draw.line(
                    [px(x, y), px(x + end * np.cos(a), y + end * np.sin(a))], fill=color, width=1
                )
    if pedestrians is not None:
        for p in np.asarray(pedestrians):
            disc(float(p[0]), float(p[1]), pedestrian_radius, PERSON)
            cx, cy = px(float(p[0]), float(p[1]))
            draw.line(
                [(cx, cy), px(float(p[0] + 0.4 * p[2]), float(p[1] + 0.4 * p[3]))],
                fill=(20, 90, 40),
                width=2,
            )
    if robot_pose is not None:
        x, y, th = (float(v) for v in robot_pose)
        outline = {"safe": (255, 200, 0), "backoff": (0, 0, 0)}.get(mode or "")
        disc(x, y, robot_radius, ROBOT, outline)
        draw.line(
            [px(x, y), px(x + robot_radius * np.cos(th), y + robot_radius * np.sin(th))],
            fill=(255, 255, 255),
            width=2,
        )
    if costmap is not None:
        cm = np.asarray(costmap, np.uint8)
        side = max(120, min(img.width, img.height) // 4)
        inset = Image.fromarray(255 - cm).convert("RGB").resize((side, side), Image.NEAREST)
        img.paste(inset, (img.width - side - 4, 4))
        draw.rectangle((img.width - side - 5, 3, img.width - 3, side + 5), outline=(0, 0, 0))
        c = img.width - 4 - side / 2
        draw.polygon(
            [(c, 4 + side / 2 - 6), (c - 4, 4 + side / 2 + 4), (c + 4, 4 + side / 2 + 4)],
            fill=ROBOT,
        )
    return np.asarray(img)


def save_animation(frames: Sequence[np.ndarray], path: str | Path, fps: int = 10) -> Path:
    """Writes frames to a GIF (``.gif``) or MP4 (``.mp4``, needs imageio-ffmpeg)."""
    import imageio.v2 as imageio

    path = Path(path)
    if not frames:
        raise ConfigError("save_animation needs at least one frame")
    path.parent.mkdir(parents=True, exist_ok=True)
    suffix = path.suffix.lower()
    if suffix == ".gif":
        imageio.mimsave(path, list(frames), duration=1.0 / fps, loop=0)
    elif suffix == ".mp4":
        imageio.mimsave(path, list(frames), fps=fps)
    else:
        raise ConfigError(f"animation path must end in .gif or .mp4, got {path.name!r}")
    return path
