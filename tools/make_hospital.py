"""Draw the built-in hospital and write it as nav_core package data.

The map is drawn from rectangles (numpy, via nav_core.layouts.Canvas) rather than shipped as an
opaque image, so every wall, door and bed can be read and changed here. Run from the repo root:

    PYTHONPATH=python python tools/make_hospital.py

It writes python/nav_core/data/hospital.{yaml,pgm}, hospital_places.yaml and the preview
docs/hospital.png. Plan (x right, y up, metres, 0.2 m walls everywhere):

    y 19.8-24.8  room_03 room_04 | storage room_19 (through a 1.0 m passage) | X | ward room_18
    y 14.1-19.4    lobby         | room_11 room_12 nurse station             | X | room_13..15
    y 11.1-13.9    lobby  =======  main corridor (2.8 m) ======================+=======
    y  5.6-10.9    lobby         | room_05 room_06 room_07                   | X | room_08..10
    y  0.2- 5.2  room_01 room_02 | ward room_16                              | X | day room_17

X is the cross corridor (2.6 m wide, x 23.0-25.6) running the full height.
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "python"))

from nav_core.layouts import Canvas, Door, Rect, furnish_patient_room  # noqa: E402
from nav_core.maps import GridMap  # noqa: E402

SIZE = (40.0, 25.0)  # [m]
RESOLUTION = 0.05  # [m/cell]

# Patient rooms: (interior, door). Door wall is the side facing the corridor or lobby.
PATIENT_ROOMS: list[tuple[Rect, Door]] = [
    # beside the lobby (doors into the lobby)
    (Rect(0.2, 0.2, 4.9, 5.2), Door("N", 1.90, 3.10)),  # room_01, 1.2 m
    (Rect(5.1, 0.2, 9.8, 5.2), Door("N", 6.35, 7.55)),  # room_02, 1.2 m
    (Rect(0.2, 19.8, 4.9, 24.8), Door("S", 1.75, 2.95)),  # room_03, 1.2 m
    (Rect(5.1, 19.8, 9.8, 24.8), Door("S", 7.00, 8.20)),  # room_04, 1.2 m
    # south of the main corridor
    (Rect(10.0, 5.6, 14.2, 10.9), Door("N", 12.70, 13.90)),  # room_05, 1.2 m
    (Rect(14.4, 5.6, 18.6, 10.9), Door("N", 14.75, 15.95)),  # room_06, 1.2 m
    (Rect(18.8, 5.6, 22.8, 10.9), Door("N", 21.15, 22.35)),  # room_07, 1.2 m
    (Rect(25.8, 5.6, 30.4, 10.9), Door("N", 26.40, 27.60)),  # room_08, 1.2 m
    (Rect(30.6, 5.6, 35.2, 10.9), Door("N", 33.50, 34.70)),  # room_09, 1.2 m
    (Rect(35.4, 5.6, 39.8, 10.9), Door("N", 36.05, 37.25)),  # room_10, 1.2 m
    # north of the main corridor
    (Rect(10.0, 14.1, 14.2, 19.4), Door("S", 10.55, 11.75)),  # room_11, 1.2 m
    (Rect(14.4, 14.1, 18.6, 19.4), Door("S", 16.90, 18.10)),  # room_12, 1.2 m
    (Rect(25.8, 14.1, 30.4, 19.4), Door("S", 28.70, 29.90)),  # room_13, 1.2 m
    (Rect(30.6, 14.1, 35.2, 19.4), Door("S", 31.20, 32.40)),  # room_14, 1.2 m
    (Rect(35.4, 14.1, 39.8, 19.4), Door("S", 38.05, 39.25)),  # room_15, 1.2 m
]

WARD_SOUTH = (Rect(10.0, 0.2, 22.8, 5.4), Door("E", 2.00, 3.20))  # room_16, 1.2 m
DAY_ROOM = (Rect(25.8, 0.2, 39.8, 5.4), Door("W", 3.35, 4.55))  # room_17, 1.2 m
WARD_NORTH = (Rect(25.8, 19.6, 39.8, 24.8), Door("W", 20.50, 21.70))  # room_18, 1.2 m
STORAGE = Rect(10.0, 19.6, 21.2, 24.8)  # room_19
NARROW_PASSAGE = Rect(21.2, 21.85, 23.0, 23.15)  # 1.3 m wide, 1.8 m long, storage <-> corridor

LOBBY = Rect(0.2, 5.4, 9.8, 19.6)
MAIN_CORRIDOR = Rect(9.8, 11.1, 39.8, 13.9)  # 2.8 m; opens into the lobby over its full width
CROSS_CORRIDOR = Rect(23.0, 0.2, 25.6, 24.8)  # 2.6 m
NURSE_STATION = Rect(18.8, 13.9, 22.8, 19.4)  # alcove open to the main corridor


def draw() -> GridMap:
    """The hospital as a GridMap with its places."""
    c = Canvas(*SIZE, RESOLUTION)
    places: dict[str, tuple[float, float]] = {}

    for space in (LOBBY, MAIN_CORRIDOR, CROSS_CORRIDOR, NURSE_STATION, STORAGE, NARROW_PASSAGE):
        c.carve(space)
    rooms = [*PATIENT_ROOMS, WARD_SOUTH, DAY_ROOM, WARD_NORTH]
    for room, door in rooms:
        c.carve(room)
        c.carve(door.opening(room))

    for i, (room, door) in enumerate(PATIENT_ROOMS, start=1):
        place, _ = furnish_patient_room(c, room, door)
        places[f"room_{i:02d}"] = place

    # Ward south (room_16): four beds, heads against the outer wall, lockers between them.
    for x in (10.6, 13.1, 15.6, 18.1):
        c.fill(Rect(x, 0.2, x + 0.9, 2.2))
        c.fill(Rect(x + 1.0, 0.2, x + 1.45, 0.65))
    for x in (11.0, 16.0):
        c.fill(Rect(x, 4.95, x + 0.45, 5.4))  # visitor chairs on the corridor-side wall
    places["room_16"] = (16.4, 3.6)

    # Day room (room_17): three tables with a chair on each long side, a vending machine.
    for cx in (29.0, 32.5, 36.0):
        c.fill(Rect(cx - 0.6, 2.2, cx + 0.6, 3.0))
        for x0 in (cx - 0.5, cx + 0.05):
            c.fill(Rect(x0, 1.5, x0 + 0.45, 1.95))
            c.fill(Rect(x0, 3.25, x0 + 0.45, 3.7))
    c.fill(Rect(39.0, 3.8, 39.8, 4.8))
    places["room_17"] = (30.75, 4.5)

    # Ward north (room_18): five beds against the outer wall.
    for x in (27.5, 30.0, 32.5, 35.0, 37.5):
        c.fill(Rect(x, 22.8, x + 0.9, 24.8))
        c.fill(Rect(x + 1.0, 24.35, x + 1.45, 24.8))
    places["room_18"] = (32.8, 21.2)

    # Storage (room_19): four shelf racks with 1.4 m aisles.
    for x in (11.0, 13.0, 15.0, 17.0):
        c.fill(Rect(x, 20.8, x + 0.6, 23.6))
    places["room_19"] = (19.4, 22.2)
    places["narrow_passage"] = (22.1, 22.5)

    # Lobby: reception desk against the west wall, waiting chairs, coffee tables, plants,
    # a round table with four chairs.
    c.fill(Rect(1.6, 12.0, 2.2, 15.0))  # reception counter (staff behind it, x 0.2-1.6)
    for y0 in (7.4, 7.9):  # two back-to-back rows of five chairs, twice
        for x0 in (1.2, 5.2):
            for k in range(5):
                c.fill(Rect(x0 + 0.6 * k, y0, x0 + 0.6 * k + 0.5, y0 + 0.5))
    for x0 in (2.05, 6.05):
        c.fill(Rect(x0, 9.4, x0 + 0.8, 10.0))  # coffee tables
    c.fill_disc(3.2, 17.0, 0.45)  # round table ...
    for dx, dy in ((0.75, 0.0), (-0.75, 0.0), (0.0, 0.75), (0.0, -0.75)):
        c.fill(Rect(3.2 + dx - 0.2, 17.0 + dy - 0.2, 3.2 + dx + 0.2, 17.0 + dy + 0.2))
    for x0 in (5.2, 5.8, 6.4, 7.0, 7.6):  # a row of chairs facing the round table
        c.fill(Rect(x0, 16.8, x0 + 0.5, 17.3))
    for px, py in ((0.6, 5.8), (9.3, 5.9), (9.3, 19.1), (0.6, 10.6)):
        c.fill_disc(px, py, 0.3)  # plants
    places["lobby"] = (6.0, 13.0)
    places["reception"] = (3.2, 13.5)
    places["waiting_area"] = (4.55, 9.0)

    # Nurse station: a counter facing the corridor (way behind it at the east end, 1.2 m),
    # a desk along the back wall.
    c.fill(Rect(18.8, 15.2, 21.6, 15.8))
    c.fill(Rect(19.2, 18.8, 22.4, 19.4))
    for x0 in (19.8, 21.2):
        c.fill(Rect(x0, 18.0, x0 + 0.45, 18.45))
    places["nurse_station"] = (20.2, 14.55)
    places["nurse_desk"] = (20.4, 17.0)

    places["corridor_west"] = (11.5, 12.5)
    places["corridor_centre"] = (18.0, 12.5)
    places["corridor_east"] = (37.5, 12.5)
    places["junction"] = (24.3, 12.5)
    places["corridor_north"] = (24.3, 23.5)
    places["corridor_south"] = (24.3, 1.5)
    return c.to_map(places)


def render(grid: GridMap, path: Path) -> None:
    """PNG preview: walls black, free white, unknown grey, places labelled."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    occ = grid.occupancy
    shade = np.where(occ < 0, 0.6, 1.0 - occ / 100.0)
    w, h = grid.size_m
    fig, ax = plt.subplots(figsize=(16, 10.5))
    ax.imshow(shade, origin="lower", cmap="gray", vmin=0, vmax=1, extent=(0, w, 0, h))
    for name, (x, y) in sorted(grid.places.items()):
        ax.plot(x, y, "o", color="tab:red", markersize=4)
        ax.annotate(
            name, (x, y), xytext=(3, 3), textcoords="offset points", fontsize=7, color="tab:blue"
        )
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(
        f"nav_core built-in hospital: {w:g} x {h:g} m at {grid.resolution} m/cell, "
        f"{sum(n.startswith('room_') for n in grid.places)} rooms"
    )
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main() -> None:
    grid = draw()
    out = grid.save(ROOT / "python" / "nav_core" / "data" / "hospital.yaml", "pgm")
    render(grid, ROOT / "docs" / "hospital.png")
    print(f"wrote {out} ({grid.width} x {grid.height} cells, {len(grid.places)} places)")


if __name__ == "__main__":
    main()
