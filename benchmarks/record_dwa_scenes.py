"""Records DWA decision scenes from real hospital episodes, for the DWA benchmarks.

Drives 16 worlds of the built-in hospital (12 pedestrians, train routes) with DWA's own action
and keeps every `--every`-th state: the 60x60 costmap, the local path and waypoint in the robot
frame, and the robot's velocity, i.e. exactly what the planner sees inside the env. The
criterion bench `rust/planners/benches/dwa.rs` and `benchmarks/dwa_numpy.py` time DWA on them.

    python benchmarks/record_dwa_scenes.py            # writes benchmarks/data/dwa_scenes.bin

File layout (little endian), one record per scene:
    u32 n_path, f32 velocity[2], f32 goal[2], f32 path[n_path][2], u8 costmap[60 * 60]
after a header: b"DWASCN01", u32 n_scenes, u32 costmap_size, f32 resolution.
"""

from __future__ import annotations

import argparse
import struct
from pathlib import Path

import numpy as np

import nav_core

OUT = Path(__file__).with_name("data") / "dwa_scenes.bin"
MAGIC = b"DWASCN01"


def local_path(path: np.ndarray, pose: tuple[float, float, float], half: float) -> np.ndarray:
    """The env's local path: from the nearest path point on, the points inside the costmap
    window (robot frame), at most 80."""
    x, y, th = pose
    c, s = np.cos(th), np.sin(th)
    d = path - np.array([x, y], np.float32)
    robot = np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], axis=1)
    start = int(np.argmin(np.hypot(d[:, 0], d[:, 1])))
    out = []
    for q in robot[start:]:
        if abs(q[0]) > half or abs(q[1]) > half:
            if out:
                break
            continue
        out.append(q)
        if len(out) >= 80:
            break
    return np.asarray(out, np.float32).reshape(-1, 2)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=400, help="batched steps (x 16 worlds)")
    parser.add_argument("--every", type=int, default=32, help="keep every n-th world-step")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=OUT)
    args = parser.parse_args()
    env = nav_core.make_vector_env(16, split="train", seed=args.seed)
    obs, info = env.reset(seed=args.seed)
    venv = env.unwrapped
    size = obs["costmap"].shape[-1]
    resolution = float(venv.engine_config.get("costmap.resolution", 0.1))
    half = 0.5 * size * resolution
    records = []
    k = 0
    for _ in range(args.steps):
        for i in range(16):
            if k % args.every == 0:
                scene = venv.scene(i)
                path = local_path(scene["path"], scene["robot_pose"], half)
                records.append(
                    (
                        path,
                        obs["velocity"][i].astype(np.float32),
                        obs["waypoint"][i].astype(np.float32),
                        obs["costmap"][i].reshape(size, size).astype(np.uint8),
                    )
                )
            k += 1
        obs, _r, _term, _trunc, info = env.step(info["expert_action"])
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with args.out.open("wb") as f:
        f.write(MAGIC + struct.pack("<IIf", len(records), size, resolution))
        for path, vel, goal, costmap in records:
            f.write(struct.pack("<I", len(path)))
            f.write(vel.astype("<f4").tobytes() + goal.astype("<f4").tobytes())
            f.write(path.astype("<f4").tobytes() + costmap.tobytes())
    print(f"{len(records)} scenes -> {args.out} ({args.out.stat().st_size / 1e3:.0f} kB)")


if __name__ == "__main__":
    main()
