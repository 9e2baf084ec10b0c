"""Cost of one learner decision + update (µs) at 100, 1,000 and 10,000 exemplars.

Each size gets a controller built with :meth:`Controller.from_arrays` (random centres in
[0, 1]^40, two exemplars per module), then times ``decide`` + ``learn`` on situations a small
perturbation away from a stored centre, so a module wins (the common case after learning).
A second column times the reflex path (no exemplar active: growth adds one) on fresh
far-away situations. Figures depend on the machine; they are never asserted by tests.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

DEFAULT_SIZES = (100, 1_000, 10_000)
MAX_SIZE = 100_000  # exemplars: 32 MB of centres
MAX_STEPS = 1_000_000
MAX_REPEATS = 100


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--sizes", type=int, nargs="+", default=list(DEFAULT_SIZES), metavar="N",
                        help=f"numbers of exemplars to time, each 1 to {MAX_SIZE:,} (default: 100 1000 10000)")
    parser.add_argument("--steps", type=int, default=2000,
                        help=f"decide+learn pairs timed per size, 1 to {MAX_STEPS:,} (default 2000)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the synthetic controller and situations (0 to 2**63 - 1)")
    parser.add_argument("--repeats", type=int, default=5,
                        help=f"time each case this many times and report the fastest, 1 to {MAX_REPEATS} (default 5): "
                             "other processes only ever add time")


def _controller(n: int, rng: np.random.Generator):
    from teseo_bullet.learner import Controller, LearnerConfig

    cfg = LearnerConfig()
    n_m = max(1, n // 2)
    centres = rng.random((n, cfg.n_inputs))
    return Controller.from_arrays(
        cfg, centres=centres, exemplar_module=np.arange(n) % n_m, weights=rng.normal(0.0, 5.0, n),
        b=np.full(n_m, -5.0), d=np.full(n_m, cfg.k_d), c=np.ones(n_m, dtype=np.int64),
        pa_deg=22.5 * rng.integers(-8, 8, n_m).astype(float), rng=rng)


def time_network(n: int, steps: int, seed: int) -> tuple[float, int]:
    """Mean µs of decide + learn when a module wins; and the exemplar count afterwards."""
    rng = np.random.default_rng(seed)
    ctl = _controller(n, rng)
    base = ctl.centres.copy()
    picks = rng.integers(0, n, steps + 1)
    xs = base[picks] + rng.normal(0.0, 0.02, (steps + 1, base.shape[1]))
    t0 = time.perf_counter()
    for t in range(steps):
        ctl.decide(xs[t], 0.0, "move_to_goal", -5.0)
        ctl.learn(-0.1, xs[t + 1], -5.0)
    elapsed = time.perf_counter() - t0
    return 1e6 * elapsed / steps, ctl.n_exemplars


def time_reflex(n: int, steps: int, seed: int) -> float:
    """Mean µs of decide + learn when no exemplar is active (the reflex acts, growth adds one)."""
    rng = np.random.default_rng(seed + 1)
    ctl = _controller(n, rng)
    # Far outside [0, 1]^40 in a random direction: no exemplar is active and no module overlaps.
    xs = 5.0 + rng.random((steps + 1, ctl.config.n_inputs)) * 10.0
    t0 = time.perf_counter()
    for t in range(steps):
        ctl.decide(xs[t], 22.5, "track_boundary", -5.0)
        ctl.learn(-0.5, xs[t + 1], -5.0)
    return 1e6 * (time.perf_counter() - t0) / steps


def main(args: argparse.Namespace) -> int:
    from teseo_bullet import checks

    for n in args.sizes:
        checks.integer("--sizes", n, 1, MAX_SIZE)
    checks.integer("--steps", args.steps, 1, MAX_STEPS)
    checks.integer("--repeats", args.repeats, 1, MAX_REPEATS)
    checks.seed("--seed", args.seed)
    print(f"best of {args.repeats}; µs per decide + learn")
    print("exemplars   network (a module wins)   reflex (growth adds one)")
    for n in args.sizes:
        net = min(time_network(n, args.steps, args.seed)[0] for _ in range(args.repeats))
        # The reflex path grows the network by one exemplar per step: time fewer steps.
        ref = min(time_reflex(n, max(20, min(args.steps, n // 5)), args.seed) for _ in range(args.repeats))
        print(f"{n:>9,}   {net:>21.1f}   {ref:>24.1f}")
    return 0
