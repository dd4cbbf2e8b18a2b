"""DWA alone on held-out routes: success, contacts and time to goal, one line per episode.

    python tools/eval_dwa.py --pedestrians 12 --first-seed 0 --episodes 100

(The issue-3 figure: 100 episodes, 12 pedestrians, split "test".)
"""

from __future__ import annotations

import argparse

import numpy as np

import nav_core


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pedestrians", type=int, default=12)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--episodes", type=int, default=100)
    args = ap.parse_args()
    env = nav_core.HospitalNavEnv(split="test", n_pedestrians=args.pedestrians)
    ok = wall_eps = person_eps = 0
    times = []
    for ep in range(args.first_seed, args.first_seed + args.episodes):
        _obs, info = env.reset(seed=ep)
        steps = wall = person = 0
        while True:
            _obs, _r, terminated, truncated, info = env.step(info["expert_action"])
            steps += 1
            wall += info["contact_wall"]
            person += info["contact_person"]
            if terminated or truncated:
                break
        ok += terminated
        wall_eps += wall > 0
        person_eps += person > 0
        if terminated:
            times.append(steps * 0.1)
        print(
            f"{ep} {env.route} steps={steps} ok={terminated} wall={wall} person={person}",
            flush=True,
        )
    print(
        f"success {ok}/{args.episodes}, wall-contact episodes {wall_eps}, "
        f"person-contact episodes {person_eps}, mean time to goal {np.mean(times):.1f} s"
    )


if __name__ == "__main__":
    main()
