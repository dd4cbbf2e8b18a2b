"""Sensing: lidar ranges against analytic geometry, people in the scan, noise, and the
egocentric costmap (costmap_2d values, orientation, what is ignored)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import nav_core
from nav_core.world import static_map

RES_MAP = 0.05
"""Cell size of the ``empty_room`` fixtures [m]: the lidar tolerance (one cell)."""
S = 60
"""Default costmap side [px] (6 m at 0.1 m)."""
CM_RES = 0.1
"""Default costmap resolution [m/px]."""
PED_R = 0.25
"""Default pedestrian radius [m]."""


def box_ranges(
    pose: tuple[float, float, float], angles: np.ndarray, box: tuple[float, float, float, float]
) -> np.ndarray:
    """Exact distance [m] from pose along each world-frame beam angle to the inside faces of
    the box (x0, y0, x1, y1)."""
    x, y, _ = pose
    x0, y0, x1, y1 = box
    c, s = np.cos(angles), np.sin(angles)
    with np.errstate(divide="ignore"):
        tx = np.where(c > 1e-12, (x1 - x) / c, np.where(c < -1e-12, (x0 - x) / c, np.inf))
        ty = np.where(s > 1e-12, (y1 - y) / s, np.where(s < -1e-12, (y0 - y) / s, np.inf))
    return np.minimum(tx, ty)


def beam_angles(world: nav_core.World) -> np.ndarray:
    """World-frame angle of every beam [rad]."""
    amin, inc, _ = world.scan_angles()
    th = world.robot_pose()[2]
    return th + amin + inc * np.arange(len(world.scan()))


def ray_disc(
    p: tuple[float, float], angles: np.ndarray, centre: np.ndarray, radius: float
) -> np.ndarray:
    """Distance [m] along each beam from p to a disc (inf where it misses)."""
    ox, oy = p[0] - centre[0], p[1] - centre[1]
    b = ox * np.cos(angles) + oy * np.sin(angles)
    cc = ox * ox + oy * oy - radius * radius
    disc = b * b - cc
    with np.errstate(invalid="ignore"):
        t = -b - np.sqrt(disc)
    return np.where((disc >= 0) & (t >= 0), t, np.inf)


# -- lidar ------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "pose", [(3.2, 2.2, 0.0), (1.7, 1.1, 0.3), (5.5, 3.6, -2.4), (0.9, 3.0, 3.1)]
)
def test_ranges_match_the_walls_of_a_known_room(
    room_6x4: nav_core.GridMap, pose: tuple[float, float, float]
) -> None:
    w = nav_core.World(room_6x4, n_pedestrians=0, seed=0)
    w.reset(pose, (3.2, 2.2))
    ranges = w.scan()
    assert ranges.dtype == np.float32
    assert ranges.shape == (720,)
    amin, inc, rmax = w.scan_angles()
    assert amin == pytest.approx(-math.pi)
    assert inc == pytest.approx(2 * math.pi / 720)
    assert rmax == pytest.approx(10.0)
    exact = box_ranges(pose, beam_angles(w), (0.2, 0.2, 6.2, 4.2))
    assert np.all(np.isfinite(ranges))
    np.testing.assert_allclose(ranges, exact, atol=RES_MAP)
    # Beam k = 360 points straight ahead (angle_min = -pi): its range follows the heading.
    ahead = box_ranges(pose, np.array([pose[2]]), (0.2, 0.2, 6.2, 4.2))[0]
    assert ranges[360] == pytest.approx(ahead, abs=RES_MAP)


def test_rotating_the_robot_rotates_the_scan(room_20x20: nav_core.GridMap) -> None:
    """Turning by a whole number of beam increments shifts the scan by that many beams."""
    w = nav_core.World(room_20x20, n_pedestrians=0, seed=0)
    w.reset((6.3, 13.1, 0.0), (10.0, 10.0))
    base = w.scan().copy()
    inc = w.scan_angles()[1]
    for shift in (90, 180, 537):
        w.reset((6.3, 13.1, shift * inc), (10.0, 10.0))
        np.testing.assert_allclose(np.roll(w.scan(), shift), base, atol=RES_MAP)


def test_beams_beyond_range_max_report_inf(room_20x20: nav_core.GridMap) -> None:
    w = nav_core.World(room_20x20, n_pedestrians=0, seed=0, config={"lidar.range_max": 2.0})
    assert w.scan_angles()[2] == pytest.approx(2.0)
    w.reset((10.2, 10.2, 0.4), (5.0, 5.0))  # 10 m from every wall
    assert np.all(np.isinf(w.scan()))
    assert np.all(w.scan() > 0)
    # 1.2 m from the east wall face (x = 20.2): only beams towards it return.
    pose = (19.0, 10.2, 0.0)
    w.reset(pose, (5.0, 5.0))
    ranges = w.scan()
    exact = box_ranges(pose, beam_angles(w), (0.2, 0.2, 20.2, 20.2))
    clear_in, clear_out = exact < 2.0 - RES_MAP, exact > 2.0 + RES_MAP
    assert clear_in.sum() > 100
    assert clear_out.sum() > 300
    np.testing.assert_allclose(ranges[clear_in], exact[clear_in], atol=RES_MAP)
    assert np.all(np.isinf(ranges[clear_out]) & (ranges[clear_out] > 0))
    assert np.all(ranges[np.isfinite(ranges)] <= 2.0 + 1e-5)


@pytest.mark.parametrize(
    ("heading", "dx", "dy"), [(0.0, 2.0, 0.0), (1.1, -1.3, 2.2), (-2.0, 0.4, -3.0)]
)
def test_a_person_appears_at_its_range_and_bearing(
    room_20x20: nav_core.GridMap, heading: float, dx: float, dy: float
) -> None:
    pose = (8.0, 9.0, heading)
    # Range 30 m: every beam returns (the room is 20 m across).
    w = nav_core.World(room_20x20, n_pedestrians=1, seed=3, config={"lidar.range_max": 30.0})
    w.reset(pose, (15.0, 15.0))
    target = (pose[0] + dx, pose[1] + dy)
    # Desired speed 0: it stands where it is put (far goal, so no re-planning either).
    w.set_pedestrian(0, target, (0.0, 0.0), goal=(19.0, 19.0), desired_speed=0.0)
    w.step(0.0, 0.0)
    centre = w.pedestrians()[0, :2].astype(np.float64)
    assert np.hypot(*(centre - target)) < 0.01
    p = w.robot_pose()
    angles = beam_angles(w)
    walls = box_ranges(p, angles, (0.2, 0.2, 20.2, 20.2))
    person = ray_disc((p[0], p[1]), angles, centre, PED_R)
    ranges = w.scan()
    np.testing.assert_allclose(ranges, np.minimum(walls, person), atol=1e-3)
    # The beam with the shortest range points at the person, in the robot frame.
    dist = math.hypot(dx, dy)
    k = int(np.argmin(ranges))
    assert ranges[k] == pytest.approx(dist - PED_R, abs=0.01)
    amin, inc, _ = w.scan_angles()
    bearing = math.atan2(dy, dx) - heading
    err = (amin + k * inc - bearing + math.pi) % (2 * math.pi) - math.pi
    assert abs(err) <= inc
    # Width: beams that hit cover the person's angular extent, 2 asin(r / d).
    hits = np.isfinite(person) & (person < walls)
    assert hits.sum() == pytest.approx(2 * math.asin(PED_R / dist) / inc, abs=2)


def test_noise_changes_ranges_but_keeps_the_mean(room_6x4: nav_core.GridMap) -> None:
    pose = (2.1, 1.7, 0.5)
    exact = nav_core.World(room_6x4, n_pedestrians=0, seed=0)
    exact.reset(pose, (3.0, 2.0))
    sigma = 0.03
    noisy = nav_core.World(room_6x4, 0, 0, config={"lidar.noise_std": sigma})
    diffs = []
    for seed in range(5):
        noisy.reset(pose, (3.0, 2.0), seed=seed)
        diffs.append(noisy.scan().astype(np.float64) - exact.scan())
    d = np.concatenate(diffs)
    n = d.size
    assert np.count_nonzero(d) > 0.99 * n
    assert abs(d.mean()) < 4 * sigma / math.sqrt(n)
    assert d.std() == pytest.approx(sigma, rel=0.1)
    # Different seeds, different noise.
    assert not np.array_equal(diffs[0], diffs[1])


# -- costmap ----------------------------------------------------------------------------------


def pixel_centre(row: int, col: int, s: int = S, res: float = CM_RES) -> tuple[float, float]:
    """Robot-frame (x forward, y left) of a costmap pixel centre (docs/conventions.md)."""
    return ((s / 2 - row - 0.5) * res, (s / 2 - col - 0.5) * res)


def single_beam(angle: float, rng: float, n: int = 720) -> tuple[np.ndarray, float, float]:
    """A scan with one return, at the beam nearest `angle` [rad]; returns ranges, amin, inc."""
    inc = 2 * math.pi / n
    ranges = np.full(n, np.inf, dtype=np.float32)
    ranges[round((angle + math.pi) / inc) % n] = rng
    return ranges, -math.pi, inc


@pytest.mark.parametrize(
    ("angle", "rng"),
    [
        (0.0, 1.57),
        (math.pi / 2, 1.23),
        (-math.pi / 2, 2.07),
        (0.6, 2.06),
        (2.9, 1.34),
        (-2.2, 2.71),
    ],
)
def test_a_single_hit_is_one_lethal_cell_where_the_beam_ends(angle: float, rng: float) -> None:
    ranges, amin, inc = single_beam(angle, rng)
    img = nav_core.costmap_from_scan(ranges, amin, inc)
    assert img.dtype == np.uint8
    assert img.shape == (S, S)
    lethal = np.argwhere(img == 254)
    assert len(lethal) == 1
    a = amin + inc * int(np.flatnonzero(np.isfinite(ranges))[0])
    hit = (rng * math.cos(a), rng * math.sin(a))
    cx, cy = pixel_centre(*lethal[0])
    # The hit lies inside the lethal pixel (half a pixel from its centre on each axis).
    assert abs(hit[0] - cx) <= CM_RES / 2 + 1e-5
    assert abs(hit[1] - cy) <= CM_RES / 2 + 1e-5


def test_orientation_front_is_row_0_and_left_is_col_0() -> None:
    front = nav_core.costmap_from_scan(*single_beam(0.0, 2.53))
    back = nav_core.costmap_from_scan(*single_beam(math.pi, 2.53))
    left = nav_core.costmap_from_scan(*single_beam(math.pi / 2, 2.53))
    right = nav_core.costmap_from_scan(*single_beam(-math.pi / 2, 2.53))
    (fr, fc), (br, _), (lr, lc), (_, rc) = (
        np.argwhere(img == 254)[0] for img in (front, back, left, right)
    )
    assert fr == 30 - 26
    assert fc in (29, 30)
    assert br == 30 + 25  # 2.53 m behind: row 55
    assert lc == 30 - 26
    assert lr in (29, 30)
    assert rc == 30 + 25


def test_inflation_follows_costmap_2d() -> None:
    """254 at the hit, 253 within robot radius + footprint padding (0.25 + 0.05 m),
    exponential decay, 0 beyond the inflation radius (0.6 m)."""
    img = nav_core.costmap_from_scan(*single_beam(0.6, 2.06))
    (r0, c0) = np.argwhere(img == 254)[0]
    rows, cols = np.mgrid[0:S, 0:S]
    d = np.hypot(rows - r0, cols - c0) * CM_RES  # centre-to-centre distance [m]
    assert np.all(img[(d > 0) & (d <= 0.30 - 1e-6)] == 253)
    assert np.all(img[d > 0.6 + 1e-6] == 0)
    ring = (d > 0.30 + 1e-6) & (d < 0.6 - 1e-6)
    expected = 252 * np.exp(-10.0 * (d[ring] - 0.30))
    assert np.all(np.abs(img[ring].astype(float) - expected) <= 1.0)
    assert np.all(img[ring] < 253)
    # Bigger robot: more inscribed cells.
    big = nav_core.costmap_from_scan(
        *single_beam(0.6, 2.06), robot_radius=0.4, inflation_radius=0.6
    )
    assert np.all(big[(d > 0) & (d <= 0.4 - 1e-6)] == 253)
    assert np.all(big[d > 0.6 + 1e-6] == 0)


def test_non_finite_and_negative_ranges_are_ignored() -> None:
    n = 720
    inc = 2 * math.pi / n
    junk = np.full(n, np.inf, dtype=np.float32)
    junk[::3] = np.nan
    junk[1::7] = -np.inf
    junk[2::11] = -0.5
    assert not nav_core.costmap_from_scan(junk, -math.pi, inc).any()
    junk[123] = 1.3
    img = nav_core.costmap_from_scan(junk, -math.pi, inc)
    clean = np.full(n, np.inf, dtype=np.float32)
    clean[123] = 1.3
    np.testing.assert_array_equal(img, nav_core.costmap_from_scan(clean, -math.pi, inc))
    assert (img == 254).sum() == 1


def test_hits_outside_the_window_leave_it_empty() -> None:
    img = nav_core.costmap_from_scan(*single_beam(0.3, 4.5))  # 6 m window: 3 m half-side
    assert not img.any()


def test_world_costmap_is_the_costmap_of_its_scan(room_6x4: nav_core.GridMap) -> None:
    """A wall 1.03 m ahead of a robot facing north appears as a lethal band across row 19."""
    w = nav_core.World(room_6x4, n_pedestrians=0, seed=0)
    w.reset((3.23, 3.17, math.pi / 2), (3.0, 2.0))  # north wall face y = 4.2
    amin, inc, _ = w.scan_angles()
    img = w.costmap()
    np.testing.assert_array_equal(img, nav_core.costmap_from_scan(w.scan(), amin, inc))
    lethal_rows = np.unique(np.argwhere(img == 254)[:, 0])
    # Front: x = 1.03 m -> row floor(30 - 10.3) = 19; nothing lethal beyond the wall.
    assert lethal_rows.min() == 19
    assert np.count_nonzero(img[19] == 254) >= 40  # the band spans the window
    assert static_map(room_6x4).obstacle_distance(3.23, 3.17) == pytest.approx(1.03, abs=1e-5)
