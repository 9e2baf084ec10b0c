"""The numbers behind the figures, against independent computations on hand-made tables."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from teseo_bullet.analysis import transforms as T


def _trials(n_runs: int = 4, n_trials: int = 6, seed: int = 7) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    rows = []
    for run in range(n_runs):
        for trial in range(1, n_trials + 1):
            rows.append(
                {
                    "run": run,
                    "trial": trial,
                    "phase": "learn",
                    "world": "office",
                    "total_reinforcement": float(-16 + 1.5 * trial + rng.normal()),
                    "steps": int(60 - 3 * trial + rng.integers(0, 4)),
                    "n_exemplars": int(10 * trial + rng.integers(0, 5)),
                    "n_modules": int(6 * trial + rng.integers(0, 3)),
                    "reflex_share": float(rng.uniform()),
                    "path_length": float(10 + rng.uniform()),
                    "min_clearance": float(rng.uniform(0.1, 0.4)),
                    "start_x": 1.0, "start_y": 1.0, "goal_x": 9.0, "goal_y": 1.0,
                }
            )
    return pd.DataFrame(rows)


def test_learning_curves_equal_an_independent_groupby():
    trials = _trials()
    curves = T.learning_curves(trials)
    for metric in T.CURVE_METRICS:
        expect = trials.groupby("trial")[metric].agg(["mean", lambda v: float(np.std(v.to_numpy(float)))])
        got = curves[curves["metric"] == metric].set_index("trial")
        np.testing.assert_allclose(got["mean"].to_numpy(), expect["mean"].to_numpy(), rtol=1e-12)
        np.testing.assert_allclose(got["std"].to_numpy(), expect.iloc[:, 1].to_numpy(), rtol=1e-12)
        assert got["n_runs"].tolist() == [4] * 6
    # ddof=1 (sample std) is available too, and differs by sqrt(n/(n-1))
    sample = T.learning_curves(trials, ["steps"], ddof=1)
    pop = curves[curves["metric"] == "steps"]
    np.testing.assert_allclose(sample["std"].to_numpy(), pop["std"].to_numpy() * math.sqrt(4 / 3), rtol=1e-12)


def test_learning_curves_keep_only_the_requested_phase():
    trials = _trials(n_runs=2, n_trials=3)
    extra = trials.assign(phase="goal2", trial=trials["trial"] + 3, steps=1000)
    curves = T.learning_curves(pd.concat([trials, extra]), ["steps"])
    assert curves["trial"].tolist() == [1, 2, 3]
    assert curves["mean"].max() < 1000


def test_paper_table1_std_is_population_std():
    # Ten integer values with the paper's mean 42.8: only ddof=0 can give a variance of 0.76.
    values = np.array([42, 43, 43, 43, 42, 44, 43, 41, 43, 44])
    assert values.mean() == pytest.approx(42.8)
    assert values.std(ddof=0) == pytest.approx(T.PAPER_TABLE1["steps"][1], abs=5e-5)


def test_table1_uses_the_last_trial_of_each_run():
    trials = _trials(n_runs=3, n_trials=5)
    table = T.table1(trials).set_index("metric")
    last = trials[trials["trial"] == 5]
    assert table.loc["steps", "mean"] == pytest.approx(last["steps"].mean())
    assert table.loc["steps", "std"] == pytest.approx(np.std(last["steps"].to_numpy(float)))
    assert table.loc["n_modules", "paper_mean"] == 47.6
    assert table.loc["total_reinforcement", "paper_std"] == 0.2108
    assert table.loc["min_clearance", "mean"] == pytest.approx(last["min_clearance"].mean())
    assert math.isnan(table.loc["reflex_share", "paper_mean"])
    assert "mean_clearance" not in table.index  # needs the steps


def test_clearance_and_reflex_share_by_hand():
    steps = pd.DataFrame(
        {
            "run": [0, 0, 0, 0, 1, 1],
            "trial": [1, 1, 1, 2, 1, 1],
            "min_range": [0.5, 0.2, 0.8, 0.3, 1.0, 0.6],
            "source": ["reflex", "network", "reflex", "network", "network", "network"],
        }
    )
    c = T.clearance(steps)
    assert c[["run", "trial"]].values.tolist() == [[0, 1], [0, 2], [1, 1]]
    np.testing.assert_allclose(c["mean_clearance"], [0.5, 0.3, 0.8])
    np.testing.assert_allclose(c["min_clearance"], [0.2, 0.3, 0.6])
    r = T.reflex_share(steps)
    assert r["steps"].tolist() == [3, 1, 2]
    assert r["reflex_steps"].tolist() == [2, 0, 0]
    np.testing.assert_allclose(r["reflex_share"], [2 / 3, 0, 0])
    table = T.table1(
        pd.DataFrame({"run": [0, 0, 1], "trial": [1, 2, 1], "phase": "learn", "steps": [3, 1, 2]}), steps
    ).set_index("metric")
    # final trials: (0, 2) with mean clearance 0.3 and (1, 1) with 0.8
    assert table.loc["mean_clearance", "mean"] == pytest.approx(0.55)
    assert table.loc["mean_clearance", "std"] == pytest.approx(0.25)


def test_trajectory_appends_the_final_pose():
    steps = pd.DataFrame(
        {
            "run": [0, 0, 0, 0], "trial": [2, 2, 2, 3], "step": [1, 0, 2, 0],
            "x": [0.25, 0.0, 0.5, 9.0], "y": [0.0, 0.0, 0.0, 9.0],
            "source": ["network", "reflex", "network", "reflex"],
            "collision": [True, False, False, False], "emergency": [False, False, True, False],
        }
    )
    trials = pd.DataFrame({"run": [0, 0], "trial": [2, 3], "final_x": [0.75, 1.0], "final_y": [0.1, 1.0]})
    path = T.trajectory(steps, trials, 0, 2)
    assert path["x"].tolist() == [0.0, 0.25, 0.5, 0.75]
    assert path["y"].tolist() == [0.0, 0.0, 0.0, pytest.approx(0.1)]
    assert path["source"].tolist() == ["reflex", "network", "network", "end"]
    assert path["collision"].tolist() == [False, True, False, False]
    assert path["emergency"].tolist() == [False, False, True, False]
    with pytest.raises(KeyError):
        T.trajectory(steps, trials, 1, 2)


def test_phase_summary_numbers_trials_within_each_phase():
    rows = []
    for run in range(2):
        for trial, phase in enumerate(["learn"] * 3 + ["goal2"] * 2 + ["goal1"] * 2, start=1):
            rows.append({"run": run, "trial": trial, "phase": phase, "steps": 10 * trial + run, "total_reinforcement": -trial})
    s = T.phase_summary(pd.DataFrame(rows))
    steps = s[s["metric"] == "steps"]
    assert steps["phase"].tolist() == ["learn"] * 3 + ["goal2"] * 2 + ["goal1"] * 2
    assert steps["phase_trial"].tolist() == [1, 2, 3, 1, 2, 1, 2]
    np.testing.assert_allclose(steps["mean"], [10.5, 20.5, 30.5, 40.5, 50.5, 60.5, 70.5])
    np.testing.assert_allclose(steps["std"], [0.5] * 7)


def test_path_efficiency_divides_by_one_plan_per_distinct_route():
    calls = []

    def planner(world, start, goal, *, robot_radius):
        calls.append((world, start, goal, robot_radius))
        return abs(goal[0] - start[0]) + abs(goal[1] - start[1])

    trials = pd.DataFrame(
        {
            "world": ["a", "a", "b", "c"],
            "start_x": [0.0, 0.0, 1.0, 0.0], "start_y": [0.0, 0.0, 1.0, 0.0],
            "goal_x": [4.0, 4.0, 1.0, 1.0], "goal_y": [0.0, 0.0, 3.0, 0.0],
            "path_length": [5.0, 4.0, 3.0, 2.0],
        }
    )
    out = T.path_efficiency(trials, {"a": "world-a", "b": "world-b"}, robot_radius=0.3, planner=planner)
    assert len(calls) == 2  # "a" planned once, "c" has no world
    assert calls[0] == ("world-a", (0.0, 0.0), (4.0, 0.0), 0.3)
    np.testing.assert_allclose(out["shortest_path"].to_numpy()[:3], [4.0, 4.0, 2.0])
    np.testing.assert_allclose(out["path_efficiency"].to_numpy()[:3], [1.25, 1.0, 1.5])
    assert math.isnan(out["path_efficiency"].iloc[3])
    # a trial that did not reach the goal has no efficiency
    unreached = T.path_efficiency(trials.assign(reached=[True, False, True, True]), {"a": "world-a", "b": "world-b"},
                                  planner=planner)
    assert unreached["shortest_path"].iloc[1] == 4.0 and math.isnan(unreached["path_efficiency"].iloc[1])
    assert unreached["path_efficiency"].iloc[0] == 1.25
    table = T.table1(out.assign(run=[0, 0, 1, 2], trial=[1, 2, 1, 1], phase="learn", steps=1)).set_index("metric")
    # final trials: run 0 trial 2 (1.0), run 1 (1.5); run 2 has none
    assert table.loc["path_efficiency", "mean"] == pytest.approx(1.25)
    assert table.loc["path_efficiency", "n_runs"] == 2


WALL_WORLD = """
name = "wall"
bounds = [0.0, 0.0, 10.0, 4.0]
[start]
x = 1.0
y = 1.0
heading_deg = 0.0
[goal]
x = 9.0
y = 1.0
[[obstacle]]
name = "wall"
kind = "wall"
center = [5.0, 1.5]
size = [0.2, 3.0]
"""


def _around_the_wall(r: float) -> float:
    """Exact shortest path from (1, 1) to (9, 1) for a disc of radius r past the wall x∈[4.9, 5.1], y∈[0, 3].

    In configuration space the wall grows by r with rounded corners: the path is a tangent from
    the start to the circle of radius r about the corner (4.9, 3), an arc over it, the 0.2 m top,
    and the mirror image down to the goal.
    """
    cx, cy = 4.9, 3.0
    d = math.hypot(1.0 - cx, 1.0 - cy)
    tangent = math.sqrt(d * d - r * r)
    at_start = math.atan2(1.0 - cy, 1.0 - cx) % (2 * math.pi)
    at_tangent_point = at_start - math.acos(r / d)
    return 2 * (tangent + r * (at_tangent_point - math.pi / 2)) + 0.2


@pytest.mark.parametrize("cell", [0.05, 0.1])
def test_path_efficiency_uses_the_known_shortest_path_within_one_cell(cell):
    from teseo_bullet.world import load_world_text

    world = load_world_text(WALL_WORLD, "wall")
    known = _around_the_wall(0.23)
    assert known == pytest.approx(9.196, abs=1e-3)  # far longer than the 8 m straight line
    trials = pd.DataFrame(
        {
            "world": ["wall", "wall"], "start_x": [1.0, 1.0], "start_y": [1.0, 1.0],
            "goal_x": [9.0, 5.0], "goal_y": [1.0, 3.6], "path_length": [1.5 * known, 6.0],
        }
    )
    out = T.path_efficiency(trials, {"wall": world}, robot_radius=0.23, cell=cell)
    assert abs(out["shortest_path"].iloc[0] - known) <= cell
    assert out["path_efficiency"].iloc[0] == pytest.approx(1.5, abs=1.5 * cell / known)
    # the second goal is in plain sight above the wall: a straight line
    assert out["shortest_path"].iloc[1] == pytest.approx(math.hypot(4.0, 2.6), abs=1e-9)
    # a goal the disc cannot reach gives nan, not an exception
    blocked = T.shortest_path_length(world, (1.0, 1.0), (4.95, 1.0), robot_radius=0.23, cell=cell)
    assert math.isnan(blocked)


def test_run_learning_on_hand_made_trials():
    steps = {0: [80, 70, 60, 50, 40, 48], 1: [60, 61, 62, 63, 64, 65]}
    coll = {0: [2, 0, 0, 1, 0, 0], 1: [0, 0, 0, 0, 0, 3]}
    reached = {0: [True] * 6, 1: [True, False, True, True, True, True]}
    rows = [{"run": r, "trial": k + 1, "phase": "learn", "steps": steps[r][k], "reached": reached[r][k],
             "collisions": coll[r][k]} for r in (1, 0) for k in range(6)]
    rows.append({"run": 0, "trial": 7, "phase": "obstacle", "steps": 300, "reached": False, "collisions": 9})
    out = T.run_learning(pd.DataFrame(rows), late_from=5, after=3).set_index("run")
    assert out.index.tolist() == [0, 1]
    assert out.loc[0, "steps_first"] == 80 and out.loc[0, "steps_late"] == pytest.approx(44.0)   # (40 + 48) / 2
    assert out.loc[0, "ratio"] == pytest.approx(0.55) and out.loc[1, "ratio"] == pytest.approx(64.5 / 60)
    assert out["reached"].tolist() == [6, 5] and out["all_reached"].tolist() == [True, False]
    assert out["collisions_after"].tolist() == [1, 3]          # trials 4–6 only (the obstacle phase excluded)
    assert out["collision_free_after"].tolist() == [False, False]
    # fewer trials than late_from: the last trial stands for the late ones
    few = T.run_learning(pd.DataFrame(rows), late_from=10).set_index("run")
    assert few.loc[0, "steps_late"] == 48 and few.loc[1, "steps_late"] == 65


def test_route_spread_by_hand():
    # run 0: trial 1 decides at (0, 0) and (1, 0); trial 2 at 3 cm, 10 cm and 1 m from those
    # places (median 0.1 m, two of three beyond 5 cm); trial 3 at trial 2's first place (0).
    # Run 1 has no trial 1, so its trial 3 is compared with nothing (no row).
    places = [(0, 1, 0.0, 0.0), (0, 1, 1.0, 0.0), (0, 2, 0.0, 0.03), (0, 2, 1.0, 0.1), (0, 2, 2.0, 0.0),
              (0, 3, 0.0, 0.03), (1, 3, 0.0, 0.0)]
    steps = pd.DataFrame(places, columns=["run", "trial", "x", "y"])
    out = T.route_spread(steps)
    assert out[["run", "trial", "steps"]].values.tolist() == [[0, 2, 3], [0, 3, 1]]
    np.testing.assert_allclose(out["median_m"], [0.1, 0.0])
    np.testing.assert_allclose(out["far_share"], [2 / 3, 0.0])
    np.testing.assert_allclose(T.route_spread(steps, near_m=0.2)["far_share"], [1 / 3, 0.0])
    for bad in (0.0, float("inf"), "0.1", False):
        with pytest.raises(ValueError, match="near_m"):
            T.route_spread(steps, near_m=bad)
    with pytest.raises(KeyError, match="route_spread needs"):
        T.route_spread(steps.drop(columns="y"))


def test_exemplar_origins_by_hand():
    from teseo_bullet.analysis.maps import SITUATION_COLUMNS

    base = {c: 1.0 for c in SITUATION_COLUMNS} | {"goal_0": 0.0}
    # run 0: n_exemplars 1, 1, 2, 4. Step 0 makes the first (base situation, at the origin);
    # step 1 makes none; step 2 (ir_00 0.8, sonar_03 0.9, at (0.3, 0.4)) lies 0.2 + 0.1 from
    # step 0; step 3 makes two (step 2's situation with goal units 0.1 / 0.9), 0.2 from step
    # 2 (0.5 from step 0), at (0.3, 0.6). Run 1: one step making 3, compared with nothing.
    s2 = base | {"ir_00": 0.8, "sonar_03": 0.9}
    s3 = s2 | {"goal_0": 0.1, "goal_1": 0.9}
    rows = [
        {"run": 0, "trial": 1, "step": 0, "x": 0.0, "y": 0.0, "n_exemplars": 1, "source": "reflex", **base},
        {"run": 0, "trial": 1, "step": 1, "x": 0.25, "y": 0.0, "n_exemplars": 1, "source": "network", **s3},
        {"run": 0, "trial": 2, "step": 0, "x": 0.3, "y": 0.4, "n_exemplars": 2, "source": "reflex", **s2},
        {"run": 0, "trial": 2, "step": 1, "x": 0.3, "y": 0.6, "n_exemplars": 4, "source": "network", **s3},
        {"run": 1, "trial": 1, "step": 0, "x": 5.0, "y": 5.0, "n_exemplars": 3, "source": "reflex", **s3},
    ]
    out = T.exemplar_origins(pd.DataFrame(rows).iloc[::-1])  # any row order
    assert out[["run", "trial", "step", "made", "source"]].values.tolist() == [
        [0, 1, 0, 1, "reflex"], [0, 2, 0, 1, "reflex"], [0, 2, 1, 2, "network"], [1, 1, 0, 3, "reflex"]]
    got = out[["nearest_l1", "ir_l1", "sonar_l1", "goal_l1", "floor_m"]].to_numpy()
    assert np.isnan(got[[0, 3]]).all()
    np.testing.assert_allclose(got[1:3], [[0.3, 0.2, 0.1, 0.0, 0.5], [0.2, 0.0, 0.0, 0.2, 0.2]], atol=1e-12)
    assert "opportunity" not in out.columns
    with pytest.raises(KeyError, match="exemplar_origins needs"):
        T.exemplar_origins(pd.DataFrame(rows).drop(columns="n_exemplars"))


def test_field_cover_by_hand():
    from teseo_bullet.analysis.maps import SITUATION_COLUMNS

    base = {c: 1.0 for c in SITUATION_COLUMNS}
    # run 0, in order: A; B = A with ir_00 0.7 (L1 0.3, squared 0.09); C = A with ir_00 0.5 and
    # sonar_00 0.8 (from A: L1 0.7, squared 0.29; from B: L1 0.4, squared 0.08); D = A again.
    # L1 at 0.4: A, then B is covered (0.3), C is not (0.7 from A) and D is A: 2 centres.
    # Squared at 0.4: A covers all; at 0.085: A, B (0.09), C (0.08 from B) covered: 2.
    a, b = dict(base), base | {"ir_00": 0.7}
    c = base | {"ir_00": 0.5, "sonar_00": 0.8}
    rows = [{"run": 0, "trial": t, "step": k, **v} for t, k, v in ((1, 0, a), (1, 1, b), (2, 0, c), (2, 1, a))]
    rows.append({"run": 1, "trial": 1, "step": 0, **c})
    steps = pd.DataFrame(rows).iloc[::-1]  # any row order
    assert T.field_cover(steps).values.tolist() == [[0, 4, 2], [1, 1, 1]]
    assert T.field_cover(steps, metric="squared")["centres"].tolist() == [1, 1]
    assert T.field_cover(steps, metric="squared", radius=0.085)["centres"].tolist() == [2, 1]
    assert T.field_cover(steps, metric="squared", radius=0.075)["centres"].tolist() == [3, 1]
    assert T.field_cover(steps, metric="euclidean", radius=0.31)["centres"].tolist() == [2, 1]  # B 0.3, C 0.539
    with pytest.raises(ValueError, match="metric"):
        T.field_cover(steps, metric="cosine")
    with pytest.raises(ValueError, match="radius"):
        T.field_cover(steps, radius=0.0)
    with pytest.raises(KeyError, match="field_cover needs"):
        T.field_cover(steps.drop(columns="goal_7"))


def test_lent_prototypes_by_hand():
    # Run 0 trial 1: a reflex step, two own-prototype network steps (z −0.5, −3), two lent
    # ones (z −1, −3). Run 0 trial 2: one reflex step only. Run 1 trial 1: one lent step, z −0.25.
    rows = [(0, 1, "reflex", -1, -1, -0.2), (0, 1, "network", 4, 4, -0.5), (0, 1, "network", 4, 4, -3.0),
            (0, 1, "network", 5, 2, -1.0), (0, 1, "network", 6, 4, -3.0), (0, 2, "reflex", -1, -1, -0.1),
            (1, 1, "network", 0, 3, -0.25)]
    steps = pd.DataFrame(rows, columns=["run", "trial", "source", "module", "prototype_module", "reward"]).iloc[::-1]
    out = T.lent_prototypes(steps)
    assert out[["run", "trial", "network_steps", "lent", "lent_worst", "own_worst"]].values.tolist() == [
        [0, 1, 4, 2, 1, 1], [0, 2, 0, 0, 0, 0], [1, 1, 1, 1, 0, 0]]
    np.testing.assert_allclose(out["lent_share"], [0.5, np.nan, 1.0])
    np.testing.assert_allclose(out["lent_reward"], [-2.0, np.nan, -0.25])
    np.testing.assert_allclose(out["own_reward"], [-1.75, np.nan, np.nan])
    with pytest.raises(KeyError, match="lent_prototypes needs"):
        T.lent_prototypes(steps.drop(columns="prototype_module"))


def test_situation_spread_by_hand():
    from teseo_bullet.analysis.maps import SITUATION_COLUMNS

    base = {c: 1.0 for c in SITUATION_COLUMNS}
    # the situations of test_field_cover_by_hand: A; B = A with ir_00 0.7; C = A with ir_00 0.5
    # and sonar_00 0.8. Run 0: trial 1 A, B; trial 2 C, A. Trial 2's one step, C to A: L1 0.7,
    # squared 0.29. Nearest in trial 1: C 0.4 (B; squared 0.08), A 0, so the medians 0.2, 0.04.
    # Run 1 has one trial (no row); run 2 trial 2 has one situation, B, 0.3 from trial 1's A.
    a, b = dict(base), base | {"ir_00": 0.7}
    c = base | {"ir_00": 0.5, "sonar_00": 0.8}
    rows = [{"run": 0, "trial": t, "step": k, **v} for t, k, v in ((1, 0, a), (1, 1, b), (2, 0, c), (2, 1, a))]
    rows += [{"run": 1, "trial": 1, "step": 0, **c}, {"run": 2, "trial": 1, "step": 0, **a},
             {"run": 2, "trial": 2, "step": 0, **b}]
    steps = pd.DataFrame(rows).iloc[::-1]  # any row order
    out = T.situation_spread(steps)
    assert out[["run", "trial", "steps"]].values.tolist() == [[0, 2, 2], [2, 2, 1]]
    np.testing.assert_allclose(out["step_median"].to_numpy(), [0.7, np.nan], atol=1e-12)
    np.testing.assert_allclose(out["previous_median"].to_numpy(), [0.2, 0.3], atol=1e-12)
    sq = T.situation_spread(steps, metric="squared")
    np.testing.assert_allclose(sq[["step_median", "previous_median"]].to_numpy()[0], [0.29, 0.04], atol=1e-12)
    with pytest.raises(ValueError, match="metric"):
        T.situation_spread(steps, metric="cosine")
    with pytest.raises(KeyError, match="situation_spread needs"):
        T.situation_spread(steps.drop(columns="ir_03"))


def test_reflex_consistency_by_hand():
    # run 0: trial 1 at (0, 0) proposing 0° and at (1, 0) proposing 90°; trial 2 passes 5 mm
    # from the first place proposing 0° (same), 8 mm from the second proposing −270° (the same
    # direction, wrapped) and 5 cm from it proposing 22.5° (too far to compare); trial 3 is at
    # the second place proposing 112.5° (differs). Run 1 has no trial 1 to compare with.
    steps = pd.DataFrame(
        {
            "run": [0, 0, 0, 0, 0, 0, 1],
            "trial": [1, 1, 2, 2, 2, 3, 2],
            "x": [0.0, 1.0, 0.005, 1.0, 1.05, 1.0, 0.0],
            "y": [0.0, 0.0, 0.0, 0.008, 0.0, 0.0, 0.0],
            "reflex_action_deg": [0.0, 90.0, 0.0, -270.0, 22.5, 112.5, 0.0],
        }
    )
    out = T.reflex_consistency(steps)
    assert out[["run", "trial", "steps", "matched", "differs"]].values.tolist() == [
        [0, 2, 3, 2, 0], [0, 3, 1, 1, 1], [1, 2, 1, 0, 0]]
    np.testing.assert_allclose(out["differs_share"].to_numpy()[:2], [0.0, 1.0])
    assert math.isnan(out["differs_share"].iloc[2])
    # a 6 cm radius also takes trial 2's third step, nearest the second place
    wide = T.reflex_consistency(steps, radius_m=0.06)
    assert wide.loc[0, ["matched", "differs"]].tolist() == [3, 1]
    for bad in (0.0, float("nan"), "1", True):
        with pytest.raises(ValueError, match="radius_m"):
            T.reflex_consistency(steps, radius_m=bad)
