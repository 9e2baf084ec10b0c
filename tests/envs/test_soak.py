"""A soak over generated worlds: random, reflex-chosen and adversarial actions, 10,000 decisions.

Whatever drives it, the robot never ends a step inside an obstacle by more than 1 cm, and
every observation is finite and in [0, 1] (SPEC §4). Each policy drives its own sequence of
generated worlds from random starts; a trial ends at the goal or after 100 decisions.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from teseo_bullet.envs.office import OfficeEnv

STEPS_PER_POLICY = 3_400  # three policies: 10,200 decisions in all
TRIAL_STEPS = 100


def _random(obs: np.ndarray, info: dict, rng: np.random.Generator) -> float:
    return float(rng.uniform(-1.0, 1.0))


def _reflex(obs: np.ndarray, info: dict, rng: np.random.Generator) -> float:
    return float(info["reflex_action"])


def _adversarial(obs: np.ndarray, info: dict, rng: np.random.Generator) -> float:
    # Steer into the nearest obstacle either ring sees (sensor k points at k·22.5° from the goal).
    k = int(np.argmin(obs[:32])) % 16
    return ((k * 22.5 + 180.0) % 360.0 - 180.0) / 180.0


@pytest.mark.slow
@pytest.mark.parametrize("policy,first_world", [(_random, 0), (_reflex, 100), (_adversarial, 200)],
                         ids=["random", "reflex", "adversarial"])
def test_soak_never_inside_an_obstacle_and_observations_in_range(policy, first_world: int) -> None:
    rng = np.random.default_rng(first_world)
    steps, world, deepest = 0, first_world, 0.0
    while steps < STEPS_PER_POLICY:
        env = OfficeEnv(world=f"gen:{world}")
        try:
            obs, info = env.reset(seed=world, options={"random_start": True})
            for _ in range(TRIAL_STEPS):
                obs, z, terminated, truncated, info = env.step([policy(obs, info, rng)])
                steps += 1
                assert obs.dtype == np.float32 and obs.shape == (40,)
                assert np.all(np.isfinite(obs)) and obs.min() >= 0.0 and obs.max() <= 1.0
                assert math.isfinite(z) and -3.0 <= z <= 0.0
                assert all(math.isfinite(info[k]) for k in ("x", "y", "heading", "odo_x", "odo_y", "goal_distance"))
                depth, name = env._sim.penetration()
                deepest = min(deepest, depth)
                assert depth > -0.01, f"gen:{world}: {-depth:.4f} m inside {name!r} after step {steps}"
                if terminated or steps >= STEPS_PER_POLICY:
                    break
        finally:
            env.close()
        world += 1
    assert steps == STEPS_PER_POLICY
