"""``bench reflexes``' bookkeeping on hand-made trial results (the trials themselves are benchmarks)."""

import math

from teseo_bullet.envs.bench import TrialCase, TrialResult, cases_for, route_spread, summary, worst


def result(world, start, noise, steps, reached=True, contacts=(0, 0, 0)):
    ratio = steps * 0.25 / 10.0 if reached else math.inf
    return TrialResult(world, start, noise, reached, steps, 10.0, ratio, *contacts, 0, 0, 0.0, 1.0)


def test_noise_seeds_repeat_only_the_own_start():
    cases = cases_for(["a", "b"], starts=2, noise_seeds=3)
    assert cases == [TrialCase("a", 0), TrialCase("a", 1), TrialCase("b", 0), TrialCase("b", 1),
                     TrialCase("a", 0, 1), TrialCase("a", 0, 2), TrialCase("b", 0, 1), TrialCase("b", 0, 2)]
    assert [c.seed for c in cases] == [0, 1, 0, 1, 1, 2, 1, 2]
    assert TrialCase("a", 0, 2).replay == "teseo-bullet trial --world a --seed 2"
    assert TrialCase("a", 3).replay == "teseo-bullet trial --world a --seed 3 --random-start"
    assert cases_for(["a"], starts=2) == [TrialCase("a", 0), TrialCase("a", 1)]


def test_route_spread_counts_worlds_whose_route_changes_by_half_or_more():
    results = [
        result("a", 0, 0, 39), result("a", 0, 1, 111), result("a", 0, 2, 39),  # 111 / 39 = 2.8
        result("b", 0, 0, 40), result("b", 0, 1, 59), result("b", 1, 0, 200),  # 59 / 40 = 1.475; random start ignored
        result("c", 0, 0, 60), result("c", 0, 1, 300, reached=False),           # not reached: its 300 steps
        result("d", 0, 0, 30),                                                  # one noise seed: skipped
    ]
    assert route_spread(results) == [("a", [39, 111, 39]), ("c", [60, 300])]
    assert route_spread(results, factor=1.4) == [("a", [39, 111, 39]), ("b", [40, 59]), ("c", [60, 300])]


def test_summary_and_worst_read_the_first_noise_seed_only():
    results = [result("a", 0, 0, 40), result("a", 0, 1, 300, reached=False), result("b", 0, 0, 80)]
    s = summary(results)
    assert s["trials"] == 2 and s["reached"] == 2
    assert [r.world for r in worst(results)] == ["b", "a"]


def test_contacts_are_counted_by_what_was_touched():
    # (contact steps, of which only obstacles below the sensors, of the rest only door posts)
    results = [result("a", 0, 0, 40, contacts=(3, 3, 0)), result("b", 0, 0, 40, contacts=(2, 1, 1)),
               result("c", 0, 0, 40, contacts=(2, 0, 1)), result("d", 0, 0, 40), result("e", 0, 0, 40, contacts=(1, 0, 0))]
    s = summary(results)
    assert (s["trials_with_contact"], s["trials_with_seen_contact"], s["trials_with_other_contact"]) == (4, 3, 2)


def test_env_set_items_reach_every_case_and_its_replay():
    items = ("reflexes.clear_leave_m=0", "sim.sensing.ir_noise_std=0")
    cases = cases_for(["a"], starts=2, noise_seeds=2, env_set=items)
    assert [c.env_set for c in cases] == [items] * 3
    assert cases[1].replay == ("teseo-bullet trial --world a --seed 1 --random-start"
                               " --env-set reflexes.clear_leave_m=0 --env-set sim.sensing.ir_noise_std=0")


def test_a_bad_env_set_item_is_one_line_and_exit_2(tmp_path):
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-m", "teseo_bullet.cli", "bench", "reflexes", "--worlds", "1",
                          "--env-set", "reflexes.clear_leave_m=-1"], capture_output=True, text=True, cwd=tmp_path)
    assert out.returncode == 2, out.stderr
    assert "clear_leave_m" in out.stderr and "Traceback" not in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []
