"""Cost per control step of the fuzzy supervisor, fast path beside skfuzzy.

Measures (best of several repeats, as timeit advises: on a shared machine the minimum is the
code's cost and the rest is other load; inputs vary every call so nothing comes from a cache):

* ``FuzzyRadius`` lookup, scalar and for 16 speeds;
* ``Supervisor.decide`` (radius lookup + switching + counters), one world;
* ``Supervisor.decide_batch`` for N = 16 worlds, per call and per world;
* ``radius_skfuzzy`` (skfuzzy ``ControlSystemSimulation.compute`` per call), on the reference
  universes (1 mm/s, 1 mm) and on coarse ones (1 cm/s, 1 cm);
* building a ``FuzzyRadius`` (once per parameter set, e.g. per NSGA-II individual);
* the action-aware rule's extra work: ``nav_core.command_clearance`` on one 720-beam scan (the
  robot node), the env's ``command_clearance`` for N worlds, and ``decide_batch`` with it.

Run on one core:  ``taskset -c 0 python benchmarks/bench_supervisor.py``
(with ``PYTHONPATH=python`` until the package is installed).
"""

from __future__ import annotations

import argparse
import platform
import time
from collections.abc import Callable

import numpy as np

from nav_core.supervisor import FuzzyRadius, Supervisor, SupervisorParams, radius_skfuzzy


def _per_call_us(fn: Callable[[], object], calls: int, repeats: int) -> float:
    """Best over ``repeats`` of the mean wall time of one ``fn()`` [us]."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(calls):
            fn()
        times.append((time.perf_counter() - t0) / calls * 1e6)
    return min(times)


def _cycler(items: list[object]) -> Callable[[], object]:
    """A callable returning the next item each call (round robin)."""
    state = {"i": 0}
    n = len(items)

    def nxt() -> object:
        i = state["i"]
        state["i"] = (i + 1) % n
        return items[i]

    return nxt


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=20000, help="calls per repeat (fast paths)")
    ap.add_argument("--ref-calls", type=int, default=300, help="calls per repeat (skfuzzy)")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--worlds", type=int, default=16)
    args = ap.parse_args()

    params = SupervisorParams()
    rng = np.random.default_rng(0)
    n = args.worlds
    k = 1024  # distinct inputs cycled through
    speeds = rng.uniform(-0.5, 1.5, k).tolist()
    dists = rng.uniform(0.0, 1.5, k).tolist()
    pol, safe, back = (np.array(a, dtype=np.float32) for a in ([1.0, 0.1], [0.5, 0.0], [-0.2, 0]))
    batch_speeds = [rng.uniform(-0.5, 1.5, n) for _ in range(64)]
    batch_dists = [rng.uniform(0.0, 1.5, n) for _ in range(64)]
    pa, sa, ba = (rng.normal(size=(n, 2)).astype(np.float32) for _ in range(3))

    t0 = time.perf_counter()
    for _ in range(5):
        radius = FuzzyRadius(params)
    build_ms = (time.perf_counter() - t0) / 5 * 1e3

    sup = Supervisor(params)
    sup_n = Supervisor(params, num_worlds=n)
    next_speed, next_dist = _cycler(speeds), _cycler(dists)
    next_bspeed, next_bdist = _cycler(batch_speeds), _cycler(batch_dists)

    rows: list[tuple[str, float, float]] = []  # (what, us per call, us per world-step)

    us = _per_call_us(lambda: radius(next_speed()), args.calls, args.repeats)
    rows.append(("FuzzyRadius(speed), scalar", us, us))
    us = _per_call_us(lambda: radius(next_bspeed()), args.calls, args.repeats)
    rows.append((f"FuzzyRadius(speeds), {n} speeds", us, us / n))
    us = _per_call_us(
        lambda: sup.decide(pol, safe, back, next_dist(), next_speed()), args.calls, args.repeats
    )
    rows.append(("Supervisor.decide (radius + switch), 1 world", us, us))
    us = _per_call_us(
        lambda: sup_n.decide_batch(pa, sa, ba, next_bdist(), next_bspeed()),
        args.calls,
        args.repeats,
    )
    rows.append((f"Supervisor.decide_batch, N={n}", us, us / n))
    us = _per_call_us(
        lambda: sup_n.decide_modes(next_bdist(), next_bspeed()), args.calls, args.repeats
    )
    rows.append((f"Supervisor.decide_modes (modes only), N={n}", us, us / n))

    # The action-aware rule (command_horizon > 0): the command clearance on real scans.
    import nav_core

    env = nav_core.make_vector_env(n, split="train", n_pedestrians=12)
    env.reset(seed=list(range(n)))
    scan = np.ascontiguousarray(env._core.batch.scan(0))
    a0, inc, _ = env._core.batch.scan_angles()
    cmds = [tuple(c) for c in rng.uniform([-0.5, -1.5], [1.5, 1.5], size=(k, 2)).tolist()]
    next_cmd = _cycler(cmds)
    batch_cmds = [rng.uniform([-0.5, -1.5], [1.5, 1.5], size=(n, 2)).astype(np.float32)
                  for _ in range(64)]  # fmt: skip
    next_bcmd = _cycler(batch_cmds)
    us = _per_call_us(
        lambda: nav_core.command_clearance(scan, a0, inc, next_cmd(), 0.25, 0.3),
        args.calls // 4,
        args.repeats,
    )
    rows.append(("nav_core.command_clearance, one 720-beam scan", us, us))
    us = _per_call_us(
        lambda: env.command_clearance(next_bcmd(), 0.3), args.calls // 4, args.repeats
    )
    rows.append((f"env.command_clearance, N={n} worlds", us, us / n))
    aware = Supervisor(SupervisorParams(command_horizon=0.3), num_worlds=n)
    clearances = [rng.uniform(0.0, 1.5, n) for _ in range(64)]
    next_cc = _cycler(clearances)
    us = _per_call_us(
        lambda: aware.decide_batch(
            pa, sa, ba, next_bdist(), next_bspeed(), command_clearance=next_cc()
        ),
        args.calls,
        args.repeats,
    )
    rows.append((f"Supervisor.decide_batch, action-aware, N={n}", us, us / n))
    env.close()

    for step, label in ((0.001, "1 mm/s, 1 mm (reference)"), (0.01, "1 cm/s, 1 cm")):
        radius_skfuzzy(0.3, params, speed_step=step, radius_step=step)  # build outside timing
        us = _per_call_us(
            lambda step=step: radius_skfuzzy(
                next_speed(), params, speed_step=step, radius_step=step
            ),
            args.ref_calls,
            args.repeats,
        )
        rows.append((f"skfuzzy ControlSystemSimulation, universes {label}", us, us))

    ref_us = rows[-2][1]
    print(f"CPU: {platform.processor() or platform.machine()}, Python {platform.python_version()}")
    print(f"FuzzyRadius build (1501-entry table): {build_ms:.1f} ms\n")
    print("| what | µs per call | µs per world-step | vs skfuzzy (ref) |")
    print("|---|---:|---:|---:|")
    for what, per_call, per_world in rows:
        print(f"| {what} | {per_call:.2f} | {per_world:.2f} | {ref_us / per_world:,.0f}× |")


if __name__ == "__main__":
    main()
