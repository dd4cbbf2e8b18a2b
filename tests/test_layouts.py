"""Layouts: the seeded generator (determinism, variety, connectivity, doors) and empty_room."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy import ndimage

from nav_core.errors import ConfigError
from nav_core.layouts import Canvas, Door, Rect, empty_room, furnish_patient_room, generate_layout
from nav_core.maps import GridMap, load_map

SEEDS = range(20)


def reachable_labels(grid: GridMap, radius_m: float) -> dict[str, int]:
    """Label (BFS component, 4-connected) of each place in the free space left for a disc
    of ``radius_m``: the obstacle mask dilated by the radius. 0 means no room there."""
    res = grid.resolution
    k = math.ceil(radius_m / res)
    yy, xx = np.mgrid[-k : k + 1, -k : k + 1]
    disc = (xx**2 + yy**2) * res**2 <= radius_m**2 + 1e-12
    blocked = ndimage.binary_dilation(grid.obstacle_mask(), structure=disc)
    labels, _ = ndimage.label(~blocked)
    return {name: int(labels[grid.world_to_cell(*p)]) for name, p in grid.places.items()}


def opening_width(grid: GridMap, a: tuple[float, float], b: tuple[float, float]) -> float:
    """Width [m] of the narrowest opening on the widest path between two points."""
    free = ~grid.obstacle_mask()
    edt = ndimage.distance_transform_edt(free)
    ra, rb = grid.world_to_cell(*a), grid.world_to_cell(*b)
    values = np.unique(edt[free])
    lo, hi = 0, int(np.searchsorted(values, min(edt[ra], edt[rb]), side="right")) - 1
    while lo < hi:
        mid = (lo + hi + 1) // 2
        labels, _ = ndimage.label(edt >= values[mid])
        if labels[ra] != 0 and labels[ra] == labels[rb]:
            lo = mid
        else:
            hi = mid - 1
    return 2.0 * float(values[lo]) * grid.resolution


def rooms_of(grid: GridMap) -> list[str]:
    return sorted(n for n in grid.places if n.startswith("room_"))


@pytest.fixture(scope="module")
def layouts() -> dict[int, GridMap]:
    return {seed: generate_layout(seed) for seed in SEEDS}


def test_same_seed_same_map():
    for seed in (0, 7, 123456789):
        a, b = generate_layout(seed), generate_layout(seed)
        assert a == b
        assert a.occupancy is not b.occupancy
    kwargs = {"corridor_length": 22.0, "n_rooms": 6, "door_width": 1.1, "furniture": False}
    assert generate_layout(5, **kwargs) == generate_layout(5, **kwargs)


def test_different_seeds_differ(layouts):
    maps = list(layouts.values())
    for i in range(len(maps)):
        for j in range(i + 1, len(maps)):
            assert maps[i] != maps[j], (i, j)
    # the plan itself varies: straight corridors and ones with a cross corridor
    with_cross = {seed for seed, m in layouts.items() if "junction" in m.places}
    assert 0 < len(with_cross) < len(layouts)
    assert len({m.occupancy.shape for m in maps}) >= 5


def test_every_place_reachable_for_a_0_3_m_disc(layouts):
    for seed, grid in layouts.items():
        labels = reachable_labels(grid, 0.3)
        assert 0 not in labels.values(), (seed, [n for n, v in labels.items() if v == 0])
        assert len(set(labels.values())) == 1, (seed, labels)


def test_room_count_places_and_separation(layouts):
    for seed, grid in layouts.items():
        rooms = rooms_of(grid)
        assert rooms == [f"room_{i:02d}" for i in range(1, 11)], seed
        assert {"corridor_west", "corridor_centre"} <= set(grid.places)
        for name, p in grid.places.items():
            assert grid.is_free(*p), (seed, name)
        # openings <= 1.3 m closed: each room is its own region, apart from the corridor
        labels = reachable_labels(grid, 0.65)
        room_labels = [labels[r] for r in rooms]
        assert 0 not in room_labels, seed
        assert len(set(room_labels)) == len(rooms), seed
        assert labels["corridor_centre"] not in room_labels, seed


@pytest.mark.parametrize("door_width", [0.9, 1.0, 1.2])
def test_doors_have_the_requested_width(door_width):
    for seed in range(4):
        grid = generate_layout(seed, door_width=door_width, n_rooms=8)
        hub = grid.places["corridor_centre"]
        for room in rooms_of(grid):
            width = opening_width(grid, grid.places[room], hub)
            assert width == pytest.approx(door_width, abs=grid.resolution + 1e-9), (seed, room)


def test_walls_are_at_least_0_15_m_and_outside_is_unknown(layouts):
    for seed, grid in list(layouts.items())[:6]:
        solid = grid.obstacle_mask()
        opened = ndimage.binary_opening(solid, structure=np.ones((3, 3), dtype=bool))
        assert np.array_equal(opened, solid), seed
        # unknown cells are never next to free ones: an occupied wall always separates them
        unknown = grid.occupancy == -1
        free = grid.occupancy == 0
        assert not (ndimage.binary_dilation(unknown) & free).any(), seed
        assert grid.occupancy[0].min() != 0  # bottom row is wall or outside


def test_l_and_t_plans_leave_unknown_outside(layouts):
    shaped = [m for m in layouts.values() if "junction" in m.places]
    assert any((m.occupancy == -1).any() for m in shaped)


def test_furniture_flag(layouts):
    for seed in (0, 1, 2):
        bare = generate_layout(seed, furniture=False)
        furnished = layouts[seed]
        assert bare != furnished
        assert (bare.occupancy == 100).sum() < (furnished.occupancy == 100).sum()
        # without furniture every room is a clear rectangle: its place has >= 1.4 m around it
        edt = ndimage.distance_transform_edt(~bare.obstacle_mask()) * bare.resolution
        for room in rooms_of(bare):
            assert edt[bare.world_to_cell(*bare.places[room])] >= 1.4, (seed, room)


def test_parameters_shape_the_layout():
    short = generate_layout(3, corridor_length=12.0, n_rooms=4, room_depth=4.0)
    long = generate_layout(3, corridor_length=60.0, n_rooms=20, room_depth=6.0)
    assert len(rooms_of(short)) == 4
    assert len(rooms_of(long)) == 20
    assert long.size_m[0] > short.size_m[0] + 40
    coarse = generate_layout(3, resolution=0.1)
    assert coarse.resolution == 0.1
    for grid in (short, long, coarse):
        labels = reachable_labels(grid, 0.3)
        assert len(set(labels.values())) == 1
        assert 0 not in labels.values()


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    data=st.data(),
    seed=st.integers(0, 2**32),
    corridor_length=st.floats(8.0, 40.0),
    room_depth=st.floats(3.0, 12.0),
    door_width=st.floats(0.8, 1.5),
    corridor_width=st.floats(1.8, 3.5),
    furniture=st.booleans(),
    resolution=st.sampled_from([0.05, 0.1]),
)
def test_any_valid_arguments_give_a_connected_layout(
    data, seed, corridor_length, room_depth, door_width, corridor_width, furniture, resolution
):
    most = 2 * math.floor((corridor_length + 0.2) / 3.2)
    n_rooms = data.draw(st.integers(1, most), label="n_rooms")
    grid = generate_layout(
        seed,
        corridor_length=corridor_length,
        n_rooms=n_rooms,
        room_depth=room_depth,
        door_width=door_width,
        corridor_width=corridor_width,
        furniture=furniture,
        resolution=resolution,
    )
    assert len(rooms_of(grid)) == n_rooms
    assert grid.resolution == resolution
    labels = reachable_labels(grid, 0.3)
    assert 0 not in labels.values(), [n for n, v in labels.items() if v == 0]
    assert len(set(labels.values())) == 1
    solid = grid.obstacle_mask()
    assert solid[0].all()
    assert solid[-1].all()
    assert solid[:, 0].all()
    assert solid[:, -1].all()


def test_generated_layout_round_trips_through_files(tmp_path):
    grid = generate_layout(11)
    assert load_map(grid.save(tmp_path / "layout.yaml")) == grid


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"seed": -1}, "seed"),
        ({"seed": 1.5}, "seed"),
        ({"seed": True}, "seed"),
        ({"corridor_length": 2.0}, "corridor_length"),
        ({"corridor_length": float("nan")}, "corridor_length"),
        ({"corridor_length": "30"}, "corridor_length"),
        ({"n_rooms": 0}, "n_rooms"),
        ({"n_rooms": 2.5}, "n_rooms"),
        ({"n_rooms": 40}, "n_rooms"),  # 30 m holds at most 18
        ({"room_depth": 1.0}, "room_depth"),
        ({"room_depth": float("inf")}, "room_depth"),
        ({"door_width": 0.5}, "door_width"),
        ({"door_width": 2.5}, "door_width"),
        ({"corridor_width": 1.0}, "corridor_width"),
        ({"furniture": "yes"}, "furniture"),
        ({"resolution": 0.0}, "resolution"),
        ({"resolution": 0.5}, "resolution"),
    ],
)
def test_bad_arguments_raise_config_error(kwargs, field):
    args = {"seed": 0, **kwargs}
    seed = args.pop("seed")
    with pytest.raises(ConfigError, match=field):
        generate_layout(seed, **args)


def test_too_many_rooms_message_says_what_fits():
    with pytest.raises(ConfigError, match=r"at most 18 rooms.*corridor_length"):
        generate_layout(0, n_rooms=40)


# -- empty_room and the drawing kit -------------------------------------------------------------


def test_empty_room():
    grid = empty_room(6.0, 4.0)
    assert grid.size_m == pytest.approx((6.4, 4.4))
    assert (grid.occupancy == 0).sum() == 120 * 80
    assert set(grid.places) == {"centre", "south_west", "south_east", "north_west", "north_east"}
    assert grid.places["centre"] == pytest.approx((3.2, 2.2), abs=grid.resolution)
    labels = reachable_labels(grid, 0.3)
    assert 0 not in labels.values()
    assert len(set(labels.values())) == 1
    walls = grid.obstacle_mask()
    assert walls[:4].all()
    assert walls[-4:].all()
    assert walls[:, :4].all()
    assert walls[:, -4:].all()
    coarse = empty_room(3.0, 3.0, resolution=0.1)
    assert coarse.occupancy.shape == (34, 34)


@pytest.mark.parametrize(
    ("args", "field"),
    [((0.5, 3.0), "width_m"), ((3.0, float("nan")), "height_m"), ((3.0, 3.0, 0.0), "resolution")],
)
def test_empty_room_bad_arguments(args, field):
    with pytest.raises(ConfigError, match=field):
        empty_room(*args)


def test_door_openings_cut_through_the_right_wall():
    room = Rect(1.0, 1.0, 4.0, 5.0)
    assert Door("N", 2.0, 3.0).opening(room) == Rect(2.0, 5.0, 3.0, 5.2)
    assert Door("S", 2.0, 3.0).opening(room) == Rect(2.0, 0.8, 3.0, 1.0)
    assert Door("E", 2.0, 3.0).opening(room) == Rect(4.0, 2.0, 4.2, 3.0)
    assert Door("W", 2.0, 3.0).opening(room) == Rect(0.8, 2.0, 1.0, 3.0)
    with pytest.raises(ConfigError, match="wall"):
        Door("X", 2.0, 3.0).opening(room)


@pytest.mark.parametrize("wall", ["N", "S", "E", "W"])
def test_furniture_keeps_the_way_from_door_to_place_clear(wall):
    room = Rect(0.2, 0.2, 4.4, 5.5) if wall in "NS" else Rect(0.2, 0.2, 5.5, 4.4)
    door = Door(wall, 3.0, 4.0)
    for seed in range(10):
        canvas = Canvas(5.7, 5.7)
        canvas.carve(room)
        canvas.carve(door.opening(room))
        place, furniture = furnish_patient_room(canvas, room, door, np.random.default_rng(seed))
        assert furniture
        assert all(room.x0 <= f.x0 < f.x1 <= room.x1 for f in furniture)
        assert all(room.y0 <= f.y0 < f.y1 <= room.y1 for f in furniture)
        grid = canvas.to_map({"place": place, "door": door.opening(room).centre})
        assert opening_width(grid, grid.places["place"], grid.places["door"]) >= 0.9 - 1e-9
