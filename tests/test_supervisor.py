"""Tests of the fuzzy safety supervisor (nav_core.supervisor)."""

from __future__ import annotations

import itertools
import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from nav_core.errors import ConfigError, NavCoreError
from nav_core.supervisor import (
    CRITICAL_SITUATION_DISTANCE,
    RADIUS_UNIVERSE,
    SIGMA_TUNING_BOUNDS,
    FuzzyRadius,
    Mode,
    SupervisedPolicy,
    Supervisor,
    SupervisorParams,
    mamdani_radius,
    radius_skfuzzy,
)

DEFAULT = SupervisorParams()
# The paper's 0.3 m back-off threshold, for tests whose distances were written around it.
BACKOFF_AT_0_3 = SupervisorParams(critical_distance=0.3)
SIGMA_FIELDS = ("sigma_v_low", "sigma_v_high", "sigma_r_small", "sigma_r_big")
TOL = 1e-3  # [m] required agreement of the fast path with skfuzzy
_DEFAULT_FAST = FuzzyRadius(DEFAULT)


@pytest.fixture(scope="module")
def default_radius() -> FuzzyRadius:
    return FuzzyRadius(DEFAULT)


# ---------------------------------------------------------------------------------------------
# Fuzzy radius
# ---------------------------------------------------------------------------------------------


def test_default_parameters_are_the_documented_ones() -> None:
    assert DEFAULT.to_dict() == {
        "sigma_v_low": 0.5,
        "sigma_v_high": 0.5,
        "sigma_r_small": 0.4,
        "sigma_r_big": 0.4,
        "critical_distance": 0.1,
        "hysteresis": 0.0,
        "backoff_release": 0.05,
        "radius_offset": 0.0,
        "command_horizon": 0.0,
        "people_ttc": 0.0,
        "people_margin": 0.1,
        "expert_safe_speed": 0.0,
        "expert_safe_people_within": 0.0,
        "expert_safe_nearest_tolerance": 0.0,
    }


def test_fast_path_matches_skfuzzy_on_dense_grid(default_radius: FuzzyRadius) -> None:
    # [0, 1.5] every 5 mm/s, plus beyond the universe and reverse speeds.
    speeds = np.concatenate(
        [
            np.linspace(0.0, 1.5, 301),
            np.linspace(-2.0, -0.001, 40),
            np.linspace(1.5001, 3.0, 20),
            [1e6, -1e6],
        ]
    )
    reference = np.array([radius_skfuzzy(s, DEFAULT) for s in speeds])
    fast = default_radius(speeds)
    assert fast.shape == speeds.shape
    np.testing.assert_allclose(fast, reference, rtol=0, atol=TOL)
    # Scalar path agrees with the array path.
    scalar = np.array([default_radius(float(s)) for s in speeds])
    np.testing.assert_allclose(scalar, fast, rtol=0, atol=1e-12)


def _rules_fire(params: SupervisorParams, speed: float) -> bool:
    """skfuzzy's centroid divides by max(area, machine eps): it is only a reference where at
    least one rule fires with a strength far above eps."""
    s = min(abs(speed), 1.5)
    w_low = math.exp(-(s**2) / (2 * params.sigma_v_low**2))
    w_high = math.exp(-((s - 1.5) ** 2) / (2 * params.sigma_v_high**2))
    return max(w_low, w_high) > 1e-9


sigma = st.floats(*SIGMA_TUNING_BOUNDS, allow_nan=False, allow_infinity=False)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    sigmas=st.tuples(sigma, sigma, sigma, sigma),
    speeds=st.lists(st.floats(-3.0, 3.0, allow_nan=False), min_size=1, max_size=5),
)
def test_fast_path_matches_skfuzzy_for_any_tuned_parameters(
    sigmas: tuple[float, float, float, float], speeds: list[float]
) -> None:
    params = SupervisorParams(*sigmas)
    speeds = [s for s in speeds if _rules_fire(params, s)]
    assume(speeds)
    fast = FuzzyRadius(params)
    for s in speeds:
        assert fast(s) == pytest.approx(radius_skfuzzy(s, params), abs=TOL)


@settings(max_examples=60, deadline=None)
@given(speed=st.floats(-3.0, 3.0, allow_nan=False))
def test_fast_path_matches_skfuzzy_at_any_speed(speed: float) -> None:
    fast = _DEFAULT_FAST(speed)
    assert isinstance(fast, float)
    assert fast == pytest.approx(radius_skfuzzy(speed, DEFAULT), abs=TOL)


def test_lookup_table_matches_direct_mamdani_between_nodes(default_radius: FuzzyRadius) -> None:
    speeds = np.linspace(0.0, 1.5, 977)  # off the table nodes
    np.testing.assert_allclose(
        default_radius(speeds), mamdani_radius(speeds, DEFAULT), rtol=0, atol=1e-6
    )


def test_radius_is_monotone_non_decreasing_in_speed(default_radius: FuzzyRadius) -> None:
    speeds = np.linspace(0.0, 2.0, 4001)
    r = default_radius(speeds)
    assert np.all(np.diff(r) >= 0.0)
    assert np.diff(default_radius.table).min() >= 0.0
    assert r[-1] - r[0] > 0.5  # it really grows: ~0.32 m at rest, ~0.98 m at 1.5 m/s


def test_radius_uses_speed_magnitude(default_radius: FuzzyRadius) -> None:
    speeds = np.linspace(0.0, 1.5, 151)
    np.testing.assert_array_equal(default_radius(-speeds), default_radius(speeds))
    assert default_radius(-0.4) == default_radius(0.4)


def test_radius_clamps_to_universe_and_treats_nan_as_top_speed(
    default_radius: FuzzyRadius,
) -> None:
    top = default_radius(1.5)
    assert default_radius(7.0) == top
    assert default_radius(math.inf) == top
    assert default_radius(math.nan) == top
    arr = default_radius(np.array([np.nan, np.inf, -np.inf, 0.0]))
    np.testing.assert_array_equal(arr[:3], [top, top, top])
    assert arr[3] == default_radius(0.0)


def test_radius_accepts_numpy_scalars_and_any_array_shape(default_radius: FuzzyRadius) -> None:
    assert isinstance(default_radius(np.float32(0.7)), float)
    assert default_radius(np.float32(0.7)) == pytest.approx(default_radius(0.7), abs=1e-7)
    assert isinstance(default_radius(1), float)
    grid = np.linspace(0, 1.5, 12).reshape(3, 4)
    out = default_radius(grid)
    assert out.shape == (3, 4)
    np.testing.assert_array_equal(out.ravel(), default_radius(grid.ravel()))


def test_radius_stays_inside_universe_for_extreme_parameters() -> None:
    for sigmas in itertools.product((0.05, 5.0), repeat=4):
        table = FuzzyRadius(SupervisorParams(*sigmas)).table
        assert np.all(np.isfinite(table))
        assert table.min() > RADIUS_UNIVERSE[0]
        assert table.max() < RADIUS_UNIVERSE[1]


def test_fast_path_stays_defined_where_skfuzzy_centroid_underflows() -> None:
    # Narrow velocity memberships: around 0.75 m/s both rule strengths are ~1e-49. skfuzzy
    # divides the moment by max(area, eps) and returns ~0 m there; the centroid of the
    # aggregate is still well defined (here, by symmetry, the middle of the universe).
    params = SupervisorParams(0.05, 0.05, 0.05, 0.05)
    fast = FuzzyRadius(params)
    assert radius_skfuzzy(0.75, params) < 1e-20  # the reference's failure, pinned down
    assert fast(0.75) == pytest.approx(0.65, abs=1e-6)
    speeds = np.linspace(0, 1.5, 1501)
    assert np.all(np.diff(fast(speeds)) >= 0.0)
    # Where a rule fires, the two still agree.
    assert fast(0.2) == pytest.approx(radius_skfuzzy(0.2, params), abs=TOL)


# ---------------------------------------------------------------------------------------------
# Switching
# ---------------------------------------------------------------------------------------------

SPEED = 1.0  # [m/s] radius ~0.86 m with the defaults: well clear of the 0.1 m back-off


def _distance(sup: Supervisor, spec: str) -> float:
    """Distance for a symbolic truth-table row, relative to r = radius(SPEED)."""
    r = sup.radius(SPEED)
    h = sup.params.hysteresis
    crit = sup.params.critical_distance
    return {
        "zero": 0.0,
        "below_crit": crit - 0.01,
        "crit": crit,  # not < crit: no back-off
        "below_release": crit + sup.params.backoff_release - 1e-9,
        "release": crit + sup.params.backoff_release,  # not < crit + release: let go
        "between": 0.5 * (crit + r),
        "just_below_r": r - 1e-9,
        "r": r,  # not < r: policy (unless latched)
        "above_r": r + 0.5 * h if h > 0 else r + 0.1,
        "r_plus_h": r + h,
        "just_above_r_plus_h": r + h + 1e-9,
        "far": r + 1.0,
        "inf": math.inf,
        "nan": math.nan,
    }[spec]


PREV_DISTANCE = {Mode.POLICY: "far", Mode.SAFE: "between", Mode.BACKOFF: "zero"}

TRUTH_TABLE = [
    # (hysteresis [m], previous mode, distance, expected mode)
    *[(0.0, prev, d, Mode.BACKOFF) for prev in Mode for d in ("zero", "below_crit", "nan")],
    *[(0.0, prev, d, Mode.SAFE) for prev in Mode for d in ("crit", "between", "just_below_r")],
    *[(0.0, prev, d, Mode.POLICY) for prev in Mode for d in ("r", "above_r", "far", "inf")],
    # with hysteresis: latched after SAFE or BACKOFF until distance > r + h
    *[(0.2, prev, d, Mode.BACKOFF) for prev in Mode for d in ("zero", "below_crit", "nan")],
    *[(0.2, prev, d, Mode.SAFE) for prev in Mode for d in ("crit", "between", "just_below_r")],
    *[
        (0.2, prev, d, Mode.SAFE)
        for prev in (Mode.SAFE, Mode.BACKOFF)
        for d in ("r", "above_r", "r_plus_h")
    ],
    *[
        (0.2, prev, d, Mode.POLICY)
        for prev in (Mode.SAFE, Mode.BACKOFF)
        for d in ("just_above_r_plus_h", "far", "inf")
    ],
    *[
        (0.2, Mode.POLICY, d, Mode.POLICY)
        for d in ("r", "above_r", "r_plus_h", "just_above_r_plus_h", "far", "inf")
    ],
]


# With the back-off latch (the default 0.05 m): backing off continues up to 0.35 m.
RELEASE_TABLE = [
    (0.0, Mode.BACKOFF, "crit", Mode.BACKOFF),
    (0.0, Mode.BACKOFF, "below_release", Mode.BACKOFF),
    (0.0, Mode.BACKOFF, "release", Mode.SAFE),
    (0.0, Mode.SAFE, "crit", Mode.SAFE),
    (0.0, Mode.POLICY, "crit", Mode.SAFE),
    (0.0, Mode.POLICY, "below_crit", Mode.BACKOFF),
]


@pytest.mark.parametrize(
    ("hysteresis", "release", "prev", "distance", "expected"),
    [(h, 0.0, p, d, e) for h, p, d, e in TRUTH_TABLE]
    + [(h, 0.05, p, d, e) for h, p, d, e in RELEASE_TABLE],
)
@pytest.mark.parametrize("batched", [False, True], ids=["single", "batched"])
def test_switching_truth_table(
    hysteresis: float, release: float, prev: Mode, distance: str, expected: Mode, batched: bool
) -> None:
    sup = Supervisor(SupervisorParams(hysteresis=hysteresis, backoff_release=release))
    policy, safe, backoff = np.array([1.0, 0.1]), np.array([0.5, 0.2]), np.array([-0.2, 0.0])
    d_prev, d_now = _distance(sup, PREV_DISTANCE[prev]), _distance(sup, distance)
    if batched:
        _, modes = sup.decide_batch(policy[None], safe[None], backoff[None], [d_prev], [SPEED])
        assert modes[0] == prev
        action, modes = sup.decide_batch(policy[None], safe[None], backoff[None], [d_now], [-SPEED])
        mode = Mode(int(modes[0]))
        action = action[0]
    else:
        assert sup.decide(policy, safe, backoff, d_prev, SPEED)[1] == prev
        action, mode = sup.decide(policy, safe, backoff, d_now, -SPEED)
        assert isinstance(mode, Mode)
    assert mode == expected
    np.testing.assert_array_equal(
        action, {Mode.POLICY: policy, Mode.SAFE: safe, Mode.BACKOFF: backoff}[expected]
    )


def test_decide_returns_the_chosen_action_object() -> None:
    sup = Supervisor(BACKOFF_AT_0_3)
    policy, safe, backoff = object(), object(), object()
    assert sup.decide(policy, safe, backoff, 5.0, 0.0) == (policy, Mode.POLICY)
    assert sup.decide(policy, safe, backoff, 0.31, 0.0) == (safe, Mode.SAFE)
    assert sup.decide(policy, safe, backoff, 0.1, 0.0) == (backoff, Mode.BACKOFF)


def test_radius_grows_with_speed_in_switching() -> None:
    # 0.6 m from an obstacle: fine when crawling, too close at full speed.
    sup = Supervisor()
    assert sup.decide("p", "s", "b", 0.6, 0.1)[1] == Mode.POLICY
    assert sup.decide("p", "s", "b", 0.6, 1.5)[1] == Mode.SAFE


@pytest.mark.parametrize("offset", [0.1, 0.25])
def test_radius_offset_measures_the_radius_from_the_robot_centre(offset: float) -> None:
    # SAFE exactly when distance + offset < r(|v|); BACKOFF still on the footprint distance.
    shifted, plain = Supervisor(SupervisorParams(radius_offset=offset)), Supervisor()
    for speed in (0.0, 0.5, 1.0, 1.5):
        r = plain.radius(speed)
        for d in np.linspace(0.0, 1.3, 131):
            shifted.reset()
            plain.reset()
            mode = shifted.decide("p", "s", "b", float(d), speed)[1]
            if d < 0.1:
                assert mode == Mode.BACKOFF
            else:
                assert mode == (Mode.SAFE if d + offset < r else Mode.POLICY), (speed, d)
    batch = Supervisor(SupervisorParams(radius_offset=offset), 3)
    modes = batch.decide_modes([0.05, r - offset - 0.01, r - offset + 0.01], [1.5] * 3)
    assert list(modes) == [Mode.BACKOFF, Mode.SAFE, Mode.POLICY]


def _run_modes(sup: Supervisor, distances: list[float], world: int = 0) -> list[Mode]:
    return [sup.decide("p", "s", "b", d, SPEED, world=world)[1] for d in distances]


def test_switch_events_are_transitions_not_active_steps() -> None:
    sup = Supervisor()
    far, near = _distance(sup, "far"), _distance(sup, "between")
    modes = _run_modes(sup, [far, near, near, far, near])
    assert modes == [Mode.POLICY, Mode.SAFE, Mode.SAFE, Mode.POLICY, Mode.SAFE]
    stats = sup.stats
    assert stats.switch_events.tolist() == [2]
    assert stats.policy_steps.tolist() == [2]
    assert stats.safe_steps.tolist() == [3]
    assert stats.backoff_steps.tolist() == [0]
    assert stats.critical_steps.tolist() == [0]
    assert stats.steps.tolist() == [5]


def test_switch_events_count_policy_to_backoff_but_not_safe_to_backoff() -> None:
    sup = Supervisor(BACKOFF_AT_0_3)
    far, near = _distance(sup, "far"), _distance(sup, "between")
    # P -> B (1), B -> S, S -> B, B -> P, P -> S (2), S -> P
    modes = _run_modes(sup, [far, 0.1, near, 0.2, far, near, far])
    assert modes == [
        Mode.POLICY,
        Mode.BACKOFF,
        Mode.SAFE,
        Mode.BACKOFF,
        Mode.POLICY,
        Mode.SAFE,
        Mode.POLICY,
    ]
    stats = sup.stats
    assert stats.switch_events.tolist() == [2]
    assert stats.backoff_steps.tolist() == [2]
    assert stats.critical_steps.tolist() == [2]


def test_first_step_inside_radius_counts_as_a_switch() -> None:
    sup = Supervisor()
    _run_modes(sup, [_distance(sup, "between")])
    assert sup.stats.switch_events.tolist() == [1]


def test_critical_steps_use_the_fixed_0_3_m_definition() -> None:
    # Back off only below 0.1 m, but a critical situation is still < 0.3 m.
    sup = Supervisor(SupervisorParams(critical_distance=0.1))
    modes = _run_modes(sup, [0.05, 0.2, 0.29, 0.3, 0.31, math.nan])
    assert modes == [Mode.BACKOFF, Mode.SAFE, Mode.SAFE, Mode.SAFE, Mode.SAFE, Mode.BACKOFF]
    assert CRITICAL_SITUATION_DISTANCE == 0.3
    assert sup.stats.critical_steps.tolist() == [4]
    assert sup.stats.backoff_steps.tolist() == [2]


def test_hysteresis_suppresses_chattering_switches() -> None:
    # Distance oscillating 5 cm around the radius: 5 switches without the latch, 1 with it.
    distances = []
    for k in range(10):
        distances.append(_distance(Supervisor(), "r") + (-0.05 if k % 2 else 0.05))
    plain = Supervisor()
    latched = Supervisor(SupervisorParams(hysteresis=0.1))
    _run_modes(plain, distances)
    _run_modes(latched, distances)
    assert plain.stats.switch_events.tolist() == [5]
    assert latched.stats.switch_events.tolist() == [1]


def test_reset_clears_only_masked_worlds() -> None:
    sup = Supervisor(num_worlds=3)
    near = _distance(sup, "between")
    for _ in range(4):
        sup.decide_modes([near, near, 0.1], [SPEED] * 3)
    sup.reset(np.array([True, False, True]))
    stats = sup.stats
    assert stats.switch_events.tolist() == [0, 1, 0]
    assert stats.safe_steps.tolist() == [0, 4, 0]
    assert stats.critical_steps.tolist() == [0, 0, 0]
    assert sup.modes.tolist() == [Mode.POLICY, Mode.SAFE, Mode.POLICY]
    # After the reset, the previous mode is POLICY again: a SAFE step is a new switch.
    sup.decide_modes([near, near, near], [SPEED] * 3)
    assert sup.stats.switch_events.tolist() == [1, 1, 1]
    sup.reset()
    assert sup.stats.steps.tolist() == [0, 0, 0]


def test_reset_keep_stats_opens_the_latch_but_keeps_counting() -> None:
    sup = Supervisor(SupervisorParams(hysteresis=0.2), num_worlds=2)
    r = sup.radius(SPEED)
    sup.decide_modes([0.5 * (0.3 + r), 0.5 * (0.3 + r)], [SPEED, SPEED])  # both SAFE
    sup.reset(np.array([True, False]), keep_stats=True)
    # Inside the hysteresis band: world 0 starts a new episode (policy), world 1 stays latched.
    modes = sup.decide_modes([r + 0.1, r + 0.1], [SPEED, SPEED])
    assert modes.tolist() == [Mode.POLICY, Mode.SAFE]
    stats = sup.stats
    assert stats.switch_events.tolist() == [1, 1]
    assert stats.safe_steps.tolist() == [1, 2]
    assert stats.policy_steps.tolist() == [1, 0]


def test_stats_are_copies() -> None:
    sup = Supervisor()
    stats = sup.stats
    stats.switch_events[0] = 99
    assert sup.stats.switch_events.tolist() == [0]


@pytest.mark.parametrize("hysteresis", [0.0, 0.15])
def test_batched_equals_single_over_random_sequences(hysteresis: float) -> None:
    rng = np.random.default_rng(12345)
    n, steps = 8, 300
    params = SupervisorParams(sigma_v_low=0.3, sigma_r_big=0.6, hysteresis=hysteresis)
    batched = Supervisor(params, num_worlds=n)
    singles = [Supervisor(params) for _ in range(n)]
    distance = rng.uniform(0.0, 1.5, n)
    for t in range(steps):
        distance = np.clip(distance + rng.normal(0.0, 0.08, n), 0.0, 2.0)
        d = distance.copy()
        d[rng.random(n) < 0.02] = np.nan
        speed = rng.uniform(-0.5, 1.5, n)
        policy = rng.normal(size=(n, 2)).astype(np.float32)
        safe = rng.normal(size=(n, 2)).astype(np.float32)
        backoff = rng.normal(size=(n, 2)).astype(np.float32)
        actions, modes = batched.decide_batch(policy, safe, backoff, d, speed)
        assert actions.dtype == np.float32
        for i, single in enumerate(singles):
            a, m = single.decide(policy[i], safe[i], backoff[i], d[i], speed[i])
            assert modes[i] == m, f"world {i} step {t}"
            np.testing.assert_array_equal(actions[i], a)
        if t == steps // 2:
            mask = rng.random(n) < 0.5
            batched.reset(mask)
            for j in np.flatnonzero(mask):
                singles[j].reset()
    b = batched.stats
    for i, single in enumerate(singles):
        s = single.stats
        for field in (
            "switch_events",
            "policy_steps",
            "safe_steps",
            "backoff_steps",
            "critical_steps",
        ):
            assert getattr(b, field)[i] == getattr(s, field)[0], (field, i)
    # The random walk visits every mode, so the comparison is not vacuous.
    assert b.policy_steps.sum() > 0
    assert b.safe_steps.sum() > 0
    assert b.backoff_steps.sum() > 0
    assert b.switch_events.sum() > n


def test_single_decide_on_a_batch_supervisor_uses_the_named_world() -> None:
    sup = Supervisor(num_worlds=2)
    sup.decide("p", "s", "b", 0.05, 0.0, world=1)
    assert sup.stats.backoff_steps.tolist() == [0, 1]
    assert sup.modes.tolist() == [Mode.POLICY, Mode.BACKOFF]


def test_batched_actions_may_have_any_trailing_shape() -> None:
    sup = Supervisor(BACKOFF_AT_0_3, num_worlds=3)
    pa, sa, ba = np.zeros((3, 2, 2)), np.ones((3, 2, 2)), np.full((3, 2, 2), 2.0)
    actions, modes = sup.decide_batch(pa, sa, ba, [5.0, 0.5, 0.0], [0.0, 1.0, 1.0])
    assert modes.tolist() == [Mode.POLICY, Mode.SAFE, Mode.BACKOFF]
    assert [a.flat[0] for a in actions] == [0.0, 1.0, 2.0]


@pytest.mark.parametrize(
    "call",
    [
        lambda s: s.decide_batch(
            np.zeros((2, 2)), np.zeros((3, 2)), np.zeros((3, 2)), np.ones(3), np.ones(3)
        ),
        lambda s: s.decide_batch(
            np.zeros((3, 2)), np.zeros((3, 2)), np.zeros((3, 2)), np.ones(2), np.ones(3)
        ),
        lambda s: s.decide_modes(np.ones(3), np.ones((3, 1))),
        lambda s: s.decide_modes(1.0, np.ones(3)),
        lambda s: s.reset(np.ones(3)),  # not bool
        lambda s: s.reset(np.ones(2, dtype=bool)),
    ],
)
def test_batched_shape_errors(call: object) -> None:
    sup = Supervisor(num_worlds=3)
    with pytest.raises(ConfigError, match=r"must .*\b3\b"):
        call(sup)  # type: ignore[operator]


@pytest.mark.parametrize("num_worlds", [0, -1, 2.5, True, "4"])
def test_bad_num_worlds(num_worlds: object) -> None:
    with pytest.raises(ConfigError, match="num_worlds"):
        Supervisor(num_worlds=num_worlds)  # type: ignore[arg-type]


# ---------------------------------------------------------------------------------------------
# SupervisedPolicy (env contract)
# ---------------------------------------------------------------------------------------------


def _obs(velocity: np.ndarray) -> dict[str, np.ndarray]:
    lead = velocity.shape[:-1]
    return {
        "costmap": np.zeros((*lead, 60, 60), dtype=np.uint8),
        "velocity": velocity.astype(np.float32),
        "waypoint": np.zeros((*lead, 2), dtype=np.float32),
    }


def test_supervised_policy_single_env() -> None:
    seen = []

    def policy(obs: dict[str, np.ndarray]) -> np.ndarray:
        seen.append(obs)
        return np.array([1.25, 0.375], dtype=np.float32)

    wrapped = SupervisedPolicy(policy, Supervisor())
    obs = _obs(np.array([-1.5, 0.0]))  # reversing at 1.5 m/s: |v| gives the big radius
    info = {
        "safe_action": np.array([0.5, 0.1], dtype=np.float32),
        "backoff_action": np.array([-0.2, 0.0], dtype=np.float32),
        "scan_clearance": 0.6,
    }
    action, mode = wrapped.act(obs, info)
    assert mode == Mode.SAFE
    assert wrapped.last_mode == Mode.SAFE
    np.testing.assert_array_equal(action, info["safe_action"])
    assert len(seen) == 1
    assert seen[0] is obs
    info["scan_clearance"] = np.float32(2.0)
    np.testing.assert_array_equal(wrapped(obs, info), [1.25, 0.375])
    info["scan_clearance"] = 0.05
    np.testing.assert_array_equal(wrapped(obs, info), info["backoff_action"])
    assert wrapped.supervisor.stats.switch_events.tolist() == [2]


def test_supervised_policy_vector_env() -> None:
    n = 4
    sup = Supervisor(BACKOFF_AT_0_3, num_worlds=n)
    wrapped = SupervisedPolicy(lambda obs: np.tile([1.0, 0.0], (len(obs["velocity"]), 1)), sup)
    obs = _obs(np.array([[0.1, 0.0], [1.5, 0.0], [1.5, 0.0], [0.0, 0.0]]))
    info = {
        "safe_action": np.full((n, 2), 0.5, dtype=np.float32),
        "backoff_action": np.full((n, 2), -0.25, dtype=np.float32),
        "scan_clearance": np.array([0.6, 0.6, 5.0, 0.1], dtype=np.float32),
        "_scan_clearance": np.ones(n, dtype=bool),  # gymnasium's vector-info masks
    }
    actions, modes = wrapped.act(obs, info)
    assert modes.tolist() == [Mode.POLICY, Mode.SAFE, Mode.POLICY, Mode.BACKOFF]
    np.testing.assert_array_equal(actions[:, 0], [1.0, 0.5, 1.0, -0.25])
    np.testing.assert_array_equal(wrapped.last_mode, modes)


@pytest.mark.parametrize("missing", ["safe_action", "backoff_action", "scan_clearance"])
def test_supervised_policy_names_missing_info_key(missing: str) -> None:
    info = {"safe_action": np.zeros(2), "backoff_action": np.zeros(2), "scan_clearance": 1.0}
    del info[missing]
    wrapped = SupervisedPolicy(lambda obs: np.zeros(2), Supervisor())
    with pytest.raises(ConfigError, match=missing):
        wrapped(_obs(np.zeros(2)), info)


def test_supervised_policy_rejects_obs_without_velocity() -> None:
    wrapped = SupervisedPolicy(lambda obs: np.zeros(2), Supervisor())
    info = {"safe_action": np.zeros(2), "backoff_action": np.zeros(2), "scan_clearance": 1.0}
    with pytest.raises(ConfigError, match="velocity"):
        wrapped({"costmap": np.zeros((60, 60), np.uint8)}, info)


# ---------------------------------------------------------------------------------------------
# Parameters: validation and files
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("suffix", [".json", ".yaml", ".yml"])
def test_save_load_round_trip(tmp_path: Path, suffix: str) -> None:
    params = SupervisorParams(0.123456789, 1.4, 0.05, 5.0, critical_distance=0.25, hysteresis=0.1)
    path = tmp_path / f"supervisor{suffix}"
    params.save(path)
    assert SupervisorParams.load(path) == params
    assert SupervisorParams.load(str(path)) == params
    assert [p.name for p in tmp_path.iterdir()] == [path.name]  # no temporary left behind
    # Overwriting works too.
    DEFAULT.save(path)
    assert SupervisorParams.load(path) == DEFAULT


def test_saved_json_is_a_small_flat_mapping(tmp_path: Path) -> None:
    path = tmp_path / "sup.json"
    DEFAULT.save(path)
    assert json.loads(path.read_text()) == DEFAULT.to_dict()


def test_dict_round_trip_and_partial_dict() -> None:
    params = SupervisorParams(0.2, 0.3, 0.4, 0.5, hysteresis=0.05)
    assert SupervisorParams.from_dict(params.to_dict()) == params
    partial = SupervisorParams.from_dict({"sigma_r_big": 0.9, "hysteresis": 1})
    assert partial == SupervisorParams(sigma_r_big=0.9, hysteresis=1.0)
    assert isinstance(partial.hysteresis, float)
    assert params.sigmas == (0.2, 0.3, 0.4, 0.5)


BAD_SIGMAS = [-0.5, 0.0, 0.01, 5.01, math.nan, math.inf, -math.inf, "0.5", True, None, [0.5]]


@pytest.mark.parametrize(("field", "value"), list(itertools.product(SIGMA_FIELDS, BAD_SIGMAS)))
def test_bad_sigma_raises_config_error_naming_field_and_range(field: str, value: object) -> None:
    with pytest.raises(ConfigError, match=rf"{field} must be a finite number in \[0\.05, 5\.0\]"):
        SupervisorParams(**{field: value})  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match=field):
        SupervisorParams.from_dict({field: value})


@pytest.mark.parametrize(
    ("field", "value"),
    list(
        itertools.product(
            ("critical_distance", "hysteresis", "radius_offset"),
            [-0.01, 1.31, math.nan, math.inf, "0.1", False],
        )
    ),
)
def test_bad_distance_raises_config_error(field: str, value: object) -> None:
    with pytest.raises(ConfigError, match=rf"{field} must be a finite number in \[0\.0, 1\.3\]"):
        SupervisorParams(**{field: value})  # type: ignore[arg-type]


def test_unknown_field_raises_config_error() -> None:
    with pytest.raises(ConfigError, match=r"unknown supervisor parameter\(s\) \['sigma_v_mid'\]"):
        SupervisorParams.from_dict({"sigma_v_mid": 0.5})


@pytest.mark.parametrize("data", [[0.5, 0.5], "sigma_v_low", 3, None])
def test_from_dict_needs_a_mapping(data: object) -> None:
    with pytest.raises(ConfigError, match="mapping"):
        SupervisorParams.from_dict(data)  # type: ignore[arg-type]


def test_config_error_is_in_the_nav_core_tree() -> None:
    with pytest.raises(NavCoreError):
        SupervisorParams(sigma_v_low=-1)
    with pytest.raises(ValueError, match="sigma_v_low"):
        SupervisorParams(sigma_v_low=-1)


def test_load_missing_file(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="does not exist"):
        SupervisorParams.load(tmp_path / "nope.json")


@pytest.mark.parametrize(
    ("name", "text", "match"),
    [
        ("bad.json", "{sigma_v_low: 0.5", "not valid JSON"),
        ("bad.json", "", "not valid JSON"),
        ("bad.yaml", "sigma_v_low: [0.5\n", "not valid YAML"),
        ("list.json", "[0.5, 0.5, 0.4, 0.4]", "must hold a mapping"),
        ("empty.yaml", "", "must hold a mapping"),
        ("neg.json", '{"sigma_r_big": -0.4}', r"sigma_r_big must be .*\[0\.05, 5\.0\]"),
        ("str.yaml", "sigma_v_high: fast\n", "sigma_v_high"),
        ("extra.json", '{"sigma_v_low": 0.5, "radius": 1.0}', "unknown"),
        ("binary.json", b"\xff\xfe\x00".decode("latin-1"), "cannot read"),
    ],
)
def test_load_malformed_file(tmp_path: Path, name: str, text: str, match: str) -> None:
    path = tmp_path / name
    path.write_text(text, encoding="latin-1")
    with pytest.raises(ConfigError, match=match):
        SupervisorParams.load(path)


def test_load_directory_is_a_config_error(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="cannot read"):
        SupervisorParams.load(tmp_path)


def test_params_are_frozen_and_hashable() -> None:
    with pytest.raises(AttributeError):
        DEFAULT.sigma_v_low = 1.0  # type: ignore[misc]
    assert hash(SupervisorParams()) == hash(DEFAULT)


def test_params_for_policy_prefers_the_explicit_file_then_the_policy_folder(
    tmp_path: Path,
) -> None:
    from nav_core.supervisor import POLICY_SUPERVISOR_FILE, default_params, params_for_policy

    folder = tmp_path / "export"
    folder.mkdir()
    # no tuned file: the default supervisor, the action-aware rule with the bundled knee
    assert params_for_policy(folder) == default_params()
    assert params_for_policy(None) == default_params()
    assert default_params().action_aware
    assert default_params() != SupervisorParams()  # not the paper's rule and sigmas
    tuned = SupervisorParams(sigma_v_low=1.2, sigma_r_big=0.3)
    tuned.save(folder / POLICY_SUPERVISOR_FILE)
    assert params_for_policy(folder) == tuned
    explicit = SupervisorParams(hysteresis=0.1)
    explicit.save(tmp_path / "mine.json")
    assert params_for_policy(folder, tmp_path / "mine.json") == explicit
    (folder / POLICY_SUPERVISOR_FILE).write_text("{not json")
    with pytest.raises(ConfigError, match=r"supervisor\.json"):
        params_for_policy(folder)


# ---------------------------------------------------------------------------------------------
# Action-aware supervisor (command_horizon > 0)
# ---------------------------------------------------------------------------------------------

AWARE = SupervisorParams(command_horizon=0.3)


def test_action_aware_leaves_the_policy_in_control_unless_its_command_closes_in() -> None:
    sup = Supervisor(AWARE, num_worlds=5)
    d = np.full(5, 0.25)  # inside the radius (0.32 m standing), outside the back-off band
    clearance = np.array([0.25, 0.40, 0.20, np.nan, 0.25])
    escalated = np.array([False, False, False, False, True])
    modes = sup.decide_modes(d, np.zeros(5), command_clearance=clearance, escalated=escalated)
    # along (keeps 0.25 m), away, closing in, unknown (NaN counts as closing), stuck.
    assert modes.tolist() == [Mode.POLICY, Mode.POLICY, Mode.SAFE, Mode.SAFE, Mode.SAFE]
    # The paper's rule on the same inputs: all SAFE.
    paper = Supervisor(DEFAULT, num_worlds=5).decide_modes(d, np.zeros(5))
    assert paper.tolist() == [Mode.SAFE] * 5


def test_action_aware_never_changes_the_back_off_or_the_outside() -> None:
    sup = Supervisor(AWARE, num_worlds=2)
    modes = sup.decide_modes(
        np.array([0.05, 2.0]), np.zeros(2), command_clearance=np.array([1.0, 0.1])
    )
    assert modes.tolist() == [Mode.BACKOFF, Mode.POLICY]


def test_action_aware_single_world_equals_batched() -> None:
    rng = np.random.default_rng(0)
    single, batch = Supervisor(AWARE), Supervisor(AWARE, num_worlds=1)
    for _ in range(300):
        d, v = rng.uniform(0.0, 1.2), rng.uniform(-0.5, 1.5)
        cc, esc = d + rng.uniform(-0.2, 0.2), bool(rng.random() < 0.1)
        _, mode = single.decide(1, 2, 3, d, v, command_clearance=cc, escalated=esc)
        modes = batch.decide_modes(
            np.array([d]), np.array([v]), command_clearance=np.array([cc]), escalated=[esc]
        )
        assert modes[0] == mode


def test_action_aware_needs_the_command_clearance() -> None:
    with pytest.raises(ConfigError, match="needs command_clearance"):
        Supervisor(AWARE).decide(1, 2, 3, 0.25, 0.0)
    with pytest.raises(ConfigError, match="needs command_clearance"):
        Supervisor(AWARE, num_worlds=2).decide_modes(np.full(2, 0.25), np.zeros(2))
    with pytest.raises(ConfigError, match=r"command_clearance=env\.command_clearance"):
        SupervisedPolicy(lambda obs: obs, Supervisor(AWARE))
    with pytest.raises(ConfigError, match="command_horizon"):
        SupervisorParams(command_horizon=-0.1)


def test_supervised_policy_asks_the_env_for_the_command_clearance() -> None:
    asked = []

    def clearance(actions: np.ndarray, horizon: float) -> np.ndarray:
        asked.append((actions.copy(), horizon))
        return np.array([0.3, 0.1])  # world 0 drives along, world 1 closes in

    n = 2
    sup = Supervisor(AWARE, num_worlds=n)
    wrapped = SupervisedPolicy(lambda obs: np.tile([1.0, 0.0], (n, 1)), sup, clearance)
    info = {
        "safe_action": np.full((n, 2), 0.5, dtype=np.float32),
        "backoff_action": np.full((n, 2), -0.25, dtype=np.float32),
        "scan_clearance": np.array([0.3, 0.3], dtype=np.float32),
        "safe_escalated": np.zeros(n, dtype=bool),
    }
    actions, modes = wrapped.act(_obs(np.zeros((n, 2))), info)
    assert modes.tolist() == [Mode.POLICY, Mode.SAFE]
    np.testing.assert_array_equal(actions[:, 0], [1.0, 0.5])
    assert asked[0][1] == pytest.approx(0.3)
    np.testing.assert_array_equal(asked[0][0], np.tile([1.0, 0.0], (n, 1)))
