"""replay_runs: the goal replay judges a module's run as the decision it was (hand-computed numbers)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from teseo_bullet.errors import ConfigError
from teseo_bullet.learner import Controller, LearnerConfig
from tests.learner.helpers import FAR, build

FAR2 = FAR + np.array([5.0, 0.0])


def switched_run(replay_runs: bool, k_z: float) -> Controller:
    """Module 0 (pa 0°, b −2, c 3 = k_exp) drives three steps; at the first one module 1 (pa 90°,
    b −0.5) is active too, so the k_exp switch borrows its 90°; at the other two it is not, and
    module 0 uses its own 0°. The robot then leaves for ground no module knows, a reflex step
    founds module 2 there, and the goal is reached."""
    ctl = build([[0.0, 0.0], [-0.3, 0.0]], [0, 1], [0.0, 0.0], b=[-2.0, -0.5], d=[0.4, 0.4], c=[3, 0],
                pa_deg=[0.0, 90.0], td_mode="module", sigma_per_c_deg=0.0, replay_beta=1.0, k_z=k_z,
                replay_runs=replay_runs)
    actions = []
    # x1: a0 = 1, a1 = 1 − 0.3/0.4 = 0.25 (active, better b): the switch → 90°.
    # x2, x3: module 1 is 0.45 and 0.6 away, inactive → module 0's own 0°.
    for x, z, nxt, b_next in (([0.0, 0.0], -0.5, [0.15, 0.0], -9.0), ([0.15, 0.0], -0.1, [0.3, 0.0], -9.0),
                              ([0.3, 0.0], -0.1, FAR, 1.0)):
        d = ctl.decide(x, 0.0, None, -9.0)
        actions.append(d.action_deg)
        assert d.module == 0
        ctl.learn(z, nxt, b_next)
    assert actions == [90.0, 0.0, 0.0]
    # Online, once, at the run's end: δ = (−0.5 − 0.1 − 0.1) + b̂ 1.0 − (−2) = 2.3, a reward:
    # b0 = −2 + 0.75·2.3 = −0.275 (c0 → 0; pa0 stays, the last step's pa + s being 0°).
    assert ctl.b[0] == pytest.approx(-0.275)
    assert ctl.pa_deg[0] == 0.0
    d = ctl.decide(FAR, 45.0, "move_to_goal", 1.0)              # growth founds module 2 (b = 1, pa 45°)
    assert d.source == "reflex"
    ctl.learn(-0.2, FAR2, 0.5)                                   # δ = −0.2 + 0.5 − 1 → b2 = 1 − 0.075·0.7
    ctl.end_trial(True)
    return ctl


def test_literal_replay_judges_the_run_against_b_as_the_trial_left_it_and_refuses_it():
    ctl = switched_run(False, k_z=-0.5)
    # Replay: module 2: δ = −0.2 + 0 − b2, b2 ← −0.2 (rate 1). Module 0's run as one transition:
    # δ = −0.7 + (−0.2) − (−0.275) = −0.625 < k_z = −0.5: rather badly, pa0 stays 0°.
    assert ctl.b[2] == pytest.approx(-0.2)
    assert ctl.b[0] == pytest.approx(-0.9)
    assert ctl.pa_deg[0] == 0.0


def test_replay_runs_judges_the_run_against_b_when_it_began_and_takes_its_mean_direction():
    ctl = switched_run(True, k_z=-0.5)
    # Judged against b0 = −2, the value the run was entered with: −0.7 − 0.2 + 2 = 1.1 ≥ k_z.
    # The run drove 90°, 0°, 0°: circular mean atan2(1, 2) = 26.57°, nearest prototype 22.5°
    # (4.07° away, 26.57° from pa0's 0°). b0 is replayed as before: −0.275 − 0.625 = −0.9.
    assert math.degrees(math.atan2(1.0, 2.0)) == pytest.approx(26.565, abs=1e-3)
    assert ctl.pa_deg[0] == 22.5
    assert ctl.b[0] == pytest.approx(-0.9)


@pytest.mark.parametrize("replay_runs, pa", [(False, 90.0), (True, 22.5)])
def test_accepted_run_moves_pa_towards_its_first_action_or_its_mean_direction(replay_runs, pa):
    ctl = switched_run(replay_runs, k_z=-5.0)     # every replayed transition within expectations
    # Read literally pa follows the action that entered the run (90°, the switch's borrowing);
    # with replay_runs the way the run actually went (26.57° → 22.5°).
    assert ctl.pa_deg[0] == pa


def test_replay_runs_is_validated_and_in_the_ours_preset():
    from teseo_bullet.learner import learner_preset

    with pytest.raises(ConfigError, match="replay_runs"):
        LearnerConfig(replay_runs=1)
    assert learner_preset("ours").replay_runs is True
    assert LearnerConfig().replay_runs is False


def test_save_mid_trial_then_continue_replays_with_the_saved_entry_values(tmp_path):
    def play(save_at: int | None):
        ctl = build([[0.0, 0.0], [-0.3, 0.0]], [0, 1], [0.0, 0.0], b=[-2.0, -0.5], d=[0.4, 0.4], c=[3, 0],
                    pa_deg=[0.0, 90.0], td_mode="module", sigma_per_c_deg=0.0, replay_beta=1.0,
                    replay_runs=True)
        steps = (([0.0, 0.0], -0.5, [0.15, 0.0], -9.0), ([0.15, 0.0], -0.1, [0.3, 0.0], -9.0),
                 ([0.3, 0.0], -0.1, FAR, 1.0))
        for k, (x, z, nxt, b_next) in enumerate(steps):
            if k == save_at:
                ctl.save(tmp_path / "mid.npz")
                ctl = Controller.load(tmp_path / "mid.npz")
            ctl.decide(x, 0.0, None, -9.0)
            ctl.learn(z, nxt, b_next)
        if save_at == 3:   # after the run was judged online (b0 = −0.275), before the replay
            ctl.save(tmp_path / "mid.npz")
            ctl = Controller.load(tmp_path / "mid.npz")
        ctl.decide(FAR, 45.0, "move_to_goal", 1.0)
        ctl.learn(-0.2, FAR2, 0.5)
        ctl.end_trial(True)
        return ctl

    never = play(None)
    for k in (1, 2, 3):
        again = play(k)
        np.testing.assert_array_equal(again.b, never.b)
        np.testing.assert_array_equal(again.pa_deg, never.pa_deg)
    assert never.pa_deg[0] == 22.5
