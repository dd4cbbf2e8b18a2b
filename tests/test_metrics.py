"""Metrics from recordings: a hand-made episode against hand-computed values, and the 95 % CI."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from nav_core.recording import EpisodeRecorder, Mode, load_episode
from nav_core_trainer.evaluation.metrics import (
    METRICS,
    PERSONAL_SPACE,
    Aggregate,
    aggregate,
    bootstrap95,
    ci95,
    episode_metrics,
    jerk_rms,
    person_distances,
    wilson95,
)

NAN = math.nan


def _recorder(**extra: object) -> EpisodeRecorder:
    return EpisodeRecorder(goal=(1.0, 1.0), source="sim", seed=3, dt=0.1, extra=dict(extra))


def _hand_made(**extra: object) -> EpisodeRecorder:
    """Four steps whose every metric is worked out by hand in the test below."""
    rec = _recorder(**extra)
    far = [5.0, 5.0, 0.0, 0.0]
    rows = [
        # t, pose, v, action, expert, mode, distance, reward, r_collision, wall, person, peds
        (0.0, (0.0, 0.0, 0.0), 0.0, (1.0, 0.0), (1.0, 0.0), Mode.POLICY, 0.50, -0.5, 0.0,
         False, False, [[2.0, 0.0, 0.0, 0.0], [NAN] * 4]),
        (0.1, (0.1, 0.0, 0.0), 0.5, (0.5, 1.5), (0.5, 0.0), Mode.SAFE, 0.20, -0.5, -2.0,
         True, False, [[0.1, 0.9, 0.0, 0.0], far]),
        (0.2, (0.1, 0.2, 0.0), 1.0, (-0.5, -1.5), None, Mode.POLICY, 0.29, 9.5, -1.5,
         True, False, [[0.1, 1.2, 0.0, 0.0], far]),
        (0.3, (0.4, 0.6, 0.0), 0.8, (1.5, 0.0), (-0.5, 0.0), Mode.BACKOFF, 0.31, -0.5, 0.0,
         False, True, [[NAN] * 4, [NAN] * 4]),
    ]  # fmt: skip
    for t, pose, v, a, e, mode, d, r, rc, cw, cp, peds in rows:
        rec.append(
            t=t, pose=pose, velocity=(v, 0.0), action=a, expert_action=e, mode=mode,
            min_obstacle_distance=d, reward=r, r_collision=rc, contact_wall=cw,
            contact_person=cp, pedestrians=np.array(peds, np.float32),
        )  # fmt: skip
    return rec


def test_every_metric_of_a_hand_made_episode(tmp_path: Path) -> None:
    path = _hand_made().save(tmp_path / "ep.npz", terminated=True, success=True)
    m = episode_metrics(load_episode(path))  # from the file, as evaluation does
    assert set(m) == set(METRICS)
    expected = {
        "total_reward": -0.5 - 0.5 + 9.5 - 0.5,
        "total_r_collision": -3.5,
        "timesteps": 4,
        # normalised differences: step 0 (0, 0); step 1 (0, 1.5/3); step 2 expert unknown;
        # step 3 (2/2, 0) -> mean of per-step means (0 + 0.125 + 0.5) / 3, in %
        "mse_expert_pct": 100 * (0.0 + 0.125 + 0.5) / 3,
        "critical_pct": 50.0,  # 0.20 and 0.29 m are below 0.3 m
        "success": 1.0,
        "timeout": 0.0,
        "contact_person_any": 1.0,
        "contact_wall_any": 1.0,
        "contact_person_steps": 1,
        "contact_wall_steps": 2,
        "path_length": 0.1 + 0.2 + 0.5,
        "time_to_goal": 0.4,  # 0.3 s of records + the last 0.1 s command
        # footprint distances (robot 0.25 m, person 0.25 m): 1.5, 0.4, 0.5, none
        "min_person_distance": 0.4,
        "intrusion_pct": 100 / 3,  # 0.4 < 0.45 m at one of the three steps with people
        # a = (5, 5, -2) m/s^2 at the midpoints, jerk (0, -70) m/s^3
        "jerk_rms": math.sqrt((0 + 70**2) / 2),
        "stalled_pct": 25.0,  # measured 0, 0.5, 1.0, 0.8 m/s: only the first below 0.05
        "safe_pct": 25.0,
        "backoff_pct": 25.0,
        "switch_events": 2,  # POLICY->SAFE and POLICY->BACKOFF
    }
    for key, value in expected.items():
        assert m[key] == pytest.approx(value, abs=1e-5), key


def test_person_radius_from_the_recording_and_a_different_space() -> None:
    ep = _hand_made(pedestrian_radius=0.35).to_episode()
    d = person_distances(ep)
    np.testing.assert_allclose(d[:3], [1.4, 0.3, 0.4], atol=1e-6)
    assert math.isnan(d[3])
    assert PERSONAL_SPACE == 0.45
    assert episode_metrics(ep)["intrusion_pct"] == pytest.approx(200 / 3)  # 0.3 and 0.4 m


def test_failed_episode_has_no_time_to_goal_and_counts_a_timeout() -> None:
    m = episode_metrics(_hand_made().to_episode(truncated=True))
    assert math.isnan(m["time_to_goal"])
    assert m["timeout"] == 1.0
    assert m["success"] == 0.0


def test_robot_recording_without_people_or_rewards() -> None:
    rec = EpisodeRecorder(goal=(0.0, 0.0), source="robot", extra={"time_to_goal": 12.5})
    for k in range(3):
        rec.append(t=0.2 * k, pose=(0.0, 0.3 * k, 0.0), velocity=(0.3 * k**2, 0.0),
                   action=(0.5, 0.0))  # fmt: skip
    m = episode_metrics(rec.to_episode(success=True))
    assert m["time_to_goal"] == 12.5  # measured by the trial logger
    assert math.isnan(m["total_reward"])
    assert math.isnan(m["mse_expert_pct"])
    assert math.isnan(m["min_person_distance"])
    assert math.isnan(m["intrusion_pct"])
    assert math.isnan(m["critical_pct"])  # distance unknown
    assert m["path_length"] == pytest.approx(0.6)
    # v = 0, 0.3, 1.2 at 0.2 s: a = 1.5, 4.5 m/s^2 -> jerk 15 m/s^3
    assert m["jerk_rms"] == pytest.approx(15.0)


def test_jerk_uses_uneven_sample_times() -> None:
    # v = t^2 sampled unevenly: acceleration 2t at the midpoints, jerk exactly 2
    t = np.array([0.0, 0.1, 0.3, 0.35, 0.6])
    assert jerk_rms(t, t**2) == pytest.approx(2.0)
    assert math.isnan(jerk_rms([0.0, 0.1], [0.0, 1.0]))


def test_ci95_equals_the_student_t_value() -> None:
    agg = ci95([1.0, 2.0, 3.0, 4.0, 5.0])
    # t_{0.975, 4} = 2.776445 (tables); s = sqrt(2.5); n = 5
    assert agg.mean == 3.0
    assert agg.ci95 == pytest.approx(2.776445 * math.sqrt(2.5) / math.sqrt(5), rel=1e-6)
    assert agg.n == 5
    two = ci95([0.0, 2.0, NAN])  # NaN left out; t_{0.975, 1} = 12.7062
    assert (two.mean, two.n) == (1.0, 2)
    assert two.ci95 == pytest.approx(12.7062 * math.sqrt(2.0) / math.sqrt(2.0), rel=1e-5)
    one = ci95([7.0])
    assert one.mean == 7.0
    assert math.isnan(one.ci95)
    assert ci95([]).n == 0


def test_aggregate_turns_episode_rates_into_percent() -> None:
    per = [{"success": 1.0, "total_reward": 10.0}, {"success": 0.0, "total_reward": 20.0}]
    agg = aggregate(per)
    assert agg["success"].mean == 50.0
    assert agg["total_reward"].mean == 15.0
    assert agg["time_to_goal"].n == 0  # absent everywhere -> undefined, not zero


def test_wilson_interval_equals_the_textbook_values_and_stays_inside_0_100() -> None:
    # 8 of 10: Wilson 95 % = [49.02, 94.33] % (Newcombe 1998, method 3)
    eight = wilson95(8, 10)
    assert eight.mean == 80.0
    assert eight.interval == pytest.approx((49.02, 94.33), abs=0.01)
    # 0 of 47 and 47 of 47: one bound exactly at the edge, the other z^2 / (n + z^2) away
    zero, full = wilson95(0, 47), wilson95(47, 47)
    edge = 100.0 * 1.959964**2 / (47 + 1.959964**2)
    assert zero.interval == pytest.approx((0.0, edge))
    assert full.interval == pytest.approx((100.0 - edge, 100.0))
    assert full.interval[1] == 100.0
    assert zero.interval[0] == 0.0


def test_every_rate_of_an_aggregate_stays_inside_0_100_percent() -> None:
    # all successes, no timeout, one critical-heavy episode: the t interval would leave 0-100
    per = [
        {"success": 1.0, "timeout": 0.0, "critical_pct": c, "total_reward": r}
        for c, r in [(0.0, 1.0), (0.0, 2.0), (0.0, 3.0), (40.0, 4.0)]
    ]
    t = ci95([p["critical_pct"] for p in per])
    assert t.mean - t.ci95 < 0.0  # what a Student t interval would report
    agg = aggregate(per)
    for key in ("success", "timeout", "critical_pct"):
        lo, hi = agg[key].interval
        assert 0.0 <= lo <= agg[key].mean <= hi <= 100.0, key
        assert lo < hi, key  # an interval, not a point, at 0 and 100 % too
    assert agg["success"].interval[1] == 100.0
    assert agg["total_reward"].symmetric  # unbounded metrics keep Student t
    assert agg["total_reward"].ci95 == pytest.approx(ci95([1.0, 2.0, 3.0, 4.0]).ci95)


def test_bootstrap_interval_is_seeded_and_round_trips_through_json() -> None:
    values = [0.0, 0.0, 5.0, 1.0, 2.0, 30.0]
    a, b = bootstrap95(values), bootstrap95(values)
    assert a == b
    assert 0.0 <= a.interval[0] < a.mean < a.interval[1] <= 100.0
    assert Aggregate.from_dict(a.to_dict()) == a
    sym = ci95([1.0, 2.0, 4.0])
    back = Aggregate.from_dict(sym.to_dict())
    assert back.symmetric
    assert back.mean == sym.mean
    assert back.ci95 == sym.ci95


def test_claims_compare_rate_intervals_not_mean_plus_minus_half_width() -> None:
    from nav_core_trainer.pipeline.claims import check_claims

    def row(reward: float, success: Aggregate) -> dict[str, Aggregate]:
        r = {k: Aggregate(1.0, 0.1, 40) for k in METRICS}
        r["total_reward"] = Aggregate(reward, 1.0, 40)
        r["success"] = success
        return r

    agg = {
        "dwa": row(-200.0, wilson95(38, 40)),
        "rl": row(-210.0, wilson95(0, 40)),
        "rl+dwa": row(-100.0, wilson95(40, 40)),
        "rl+dwa+supervisor": row(-150.0, wilson95(39, 40)),
    }
    claim = check_claims(agg)[0]
    assert claim["holds"]
    assert claim["significant"]
    assert claim["numbers"]["success rl+dwa"] == pytest.approx(
        (100.0, *agg["rl+dwa"]["success"].interval)
    )
    # overlapping reward intervals: holds, not significant
    agg["dwa"]["total_reward"] = Aggregate(-101.5, 1.0, 40)
    claim = check_claims(agg)[0]
    assert claim["holds"]
    assert not claim["significant"]


def test_table_i_adds_success_and_path_length_in_their_units() -> None:
    from nav_core_trainer.evaluation.metrics import Aggregate
    from nav_core_trainer.evaluation.report import TABLE_I_EXTRA, TABLE_I_METRICS, table_i_markdown

    row = {k: Aggregate(1.0, 0.5, 10) for k in TABLE_I_METRICS}
    row["success"] = Aggregate(80.0, 10.0, 10)  # aggregates hold shares in %
    row["path_length"] = Aggregate(19.5, 1.25, 10)
    table = table_i_markdown({"dwa": row})
    assert TABLE_I_EXTRA == ("success", "path_length")
    header, _, line = table.splitlines()
    assert header.endswith("| Success (ours) | Path length (ours) |")
    assert line.endswith("| 80.0 ± 10.0 % | 19.5 ± 1.2 |")


def test_tables_tell_apart_policies_exported_to_folders_of_one_name(tmp_path: Path) -> None:
    from nav_core_trainer.evaluation.metrics import Aggregate
    from nav_core_trainer.evaluation.report import label, labels, write_table_md

    a, b = "runs/people/export", "runs/no_term/export"
    algos = ["dwa", a, f"{a}+supervisor", b, f"{b}+supervisor"]
    assert labels(algos) == {
        "dwa": "DWA",
        a: "people/export",
        f"{a}+supervisor": "people/export+Supervisor",
        b: "no_term/export",
        f"{b}+supervisor": "no_term/export+Supervisor",
    }
    assert label(a) == "export"  # alone, the folder's own name
    assert labels(["dwa", a]) == {"dwa": "DWA", a: "export"}
    row = {"success": Aggregate(80.0, 10.0, 10)}
    text = write_table_md({k: row for k in algos}, tmp_path / "t.md", metrics=["success"])
    text = text.read_text()
    shown = [line.split("|")[1].strip() for line in text.splitlines() if line.startswith("| ")]
    assert shown[1:] == [labels(algos)[k] for k in algos]  # after the header row
