"""The planner and the distances at any size: bounded queries agree with the exact ones,
memory grows with the grid and the obstacles' own footprints, limits are one-line errors."""

from __future__ import annotations

import math
import tracemalloc

import numpy as np
import pytest

from teseo_bullet.errors import ConfigError, WorldError
from teseo_bullet.planning import (
    MAX_GRID_CELLS,
    GridTooLargeError,
    _grid,
    free_mask,
    grid_shape,
    point_free,
    shortest_path,
)
from teseo_bullet.world import Obstacle, World, load_world, load_world_text


def _random_world(rng: np.random.Generator, n: int) -> World:
    """n boxes (turned any way) and cylinders of all sizes, overlapping, in a 20 x 12 m world."""
    obs = []
    for k in range(n):
        cx, cy = rng.uniform(-1.0, 21.0), rng.uniform(-1.0, 13.0)
        if rng.random() < 0.5:
            size = (float(rng.uniform(0.01, 3.0)), float(rng.uniform(0.01, 0.5)))
            obs.append(Obstacle(f"b{k}", "box", "box", (cx, cy), size, 1.0, float(rng.uniform(-math.pi, math.pi))))
        else:
            d = float(rng.uniform(0.01, 1.5))
            obs.append(Obstacle(f"c{k}", "furniture", "cylinder", (cx, cy), (d, d), 1.0, 0.0))
    return World(name="r", source="r.toml", sha256="", bounds=(0.0, 0.0, 20.0, 12.0), obstacles=tuple(obs),
                 start=(0.0, 0.0, 0.0), goal=(1.0, 1.0), goal_radius=0.25, regions={})


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_bounded_distances_are_the_exact_ones_below_the_bound(seed):
    rng = np.random.default_rng(seed)
    w = _random_world(rng, 300)
    pts = rng.uniform([-3.0, -3.0], [23.0, 15.0], (4000, 2))  # some outside the bounds
    brute = np.array([o.signed_distance(pts) for o in w.obstacles]).min(axis=0)
    exact = w.signed_distance(pts)
    np.testing.assert_array_equal(exact, brute)  # bit for bit, blocks or not
    for within in (0.0, 0.23, 1.0, 5.0):
        d = w.signed_distance(pts, within=within)
        near = exact < within
        np.testing.assert_array_equal(d[near], exact[near])
        assert (d[~near] >= within).all()
        np.testing.assert_array_equal(point_free(w, pts, within), point_free(w, pts, within) & (exact >= within))
    xs, ys = np.arange(-1.0, 21.0, 0.07), np.arange(-1.0, 13.0, 0.09)
    gx, gy = np.meshgrid(xs, ys)
    exact_grid = w.signed_distance(np.column_stack([gx.ravel(), gy.ravel()])).reshape(gx.shape)
    grid = w.signed_distance_grid(xs, ys, within=0.23)
    near = exact_grid < 0.23
    np.testing.assert_array_equal(grid[near], exact_grid[near])
    assert (grid[~near] >= 0.23).all()


def _posts(n: int, spacing: float = 0.59, duplicate: bool = False) -> str:
    """A hall of n x n posts (0.1 m cylinders), start and goal in opposite corners."""
    side = 0.6 + spacing * (n - 1) + 0.6
    lines = [f"bounds = [0.0, 0.0, {side!r}, {side!r}]", "[start]", "x = 0.3", "y = 0.3", "heading_deg = 0.0",
             "[goal]", f"x = {side - 0.3!r}", f"y = {side - 0.3!r}"]
    for i in range(n):
        for j in range(n):
            lines += ["[[obstacle]]", f'name = "p{i}_{j}"', 'kind = "furniture"', 'shape = "cylinder"',
                      f"center = [{0.6 + spacing * i!r}, {0.6 + spacing * j!r}]", "diameter = 0.1"]
    if duplicate:
        lines += ["[[obstacle]]", 'name = "p0_0"', 'kind = "box"', f"center = [{side / 2!r}, 0.3]", "size = [0.1, 0.1]"]
    return "\n".join(lines) + "\n"


def test_ten_thousand_posts_build_the_grid_with_bounded_memory():
    # the hall: 10,000 posts in about 60 x 60 m (1.44 million cells at 0.05 m); once
    # the planner built a cells x obstacles array here (107 GiB)
    w = load_world_text(_posts(100), "posts")
    assert len(w.obstacles) == 10_000
    tracemalloc.start()
    try:
        grid = _grid(w, 0.23, 0.05)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert grid.free.shape == (1192, 1192)  # 59.6 m at 0.05 m
    assert peak < 80e6  # the grid's own arrays (≈ 25 MB), never cells x obstacles
    assert 0.25 < grid.free.mean() < 0.35
    # the grid agrees with the exact test on a sample of its cells
    rng = np.random.default_rng(0)
    iy, ix = rng.integers(0, 1192, 2000), rng.integers(0, 1192, 2000)
    pts = np.column_stack([grid.x0 + ix * grid.cell, grid.y0 + iy * grid.cell])
    np.testing.assert_array_equal(grid.free[iy, ix], point_free(w, pts, 0.23))


def test_a_duplicate_among_ten_thousand_obstacles_is_found():
    with pytest.raises(WorldError, match=r"^posts.toml: obstacle\[10000\].name: duplicate name 'p0_0' "
                                         r"\(also obstacle\[0\] of posts.toml\)$"):
        load_world_text(_posts(100, duplicate=True), "posts")


def test_a_hall_of_posts_plans_through_the_rows():
    w = load_world_text(_posts(30), "posts")  # 900 posts, 18.3 m square
    plan = shortest_path(w, w.start[:2], w.goal)
    straight = math.dist(w.start[:2], w.goal)
    # the free space is a lattice of lanes 0.03 m wider than the robot: the path keeps to them,
    # well short of the Manhattan length
    assert straight < plan.length < 2 * straight / math.sqrt(2)
    dense = np.concatenate([a + np.linspace(0, 1, 50)[:, None] * (b - a) for a, b in zip(plan.points[:-1], plan.points[1:])])
    assert w.signed_distance(dense).min() >= 0.23 - 1e-3
    mask = free_mask(w, np.arange(0.3, 18.0, 0.5), np.arange(0.3, 18.0, 0.5), reachable=True)
    assert mask.any()


def test_the_grid_limit_names_the_smallest_cell_that_fits():
    text = load_world("office").to_toml().replace("bounds = [", "bounds = [-9000.0, -9000.0, 9000.0, 9000.0] #", 1)
    w = load_world_text(text, "big")
    with pytest.raises(GridTooLargeError, match=r"^big.toml: bounds .* make a planner grid of 360,000 x 360,000 cells "
                                                r"at 0.05 m \(at most 4,000,000\); use a cell of at least 9.09 m$"):
        shortest_path(w, w.start[:2], w.goal)
    ny, nx = grid_shape(w, 9.09)
    assert nx * ny <= MAX_GRID_CELLS
    for bad in (0.0, -1.0, math.nan, math.inf, 1e-4, 100.0):
        with pytest.raises(ConfigError, match="cell: expected a grid step from 0.001 to 20 m"):
            shortest_path(load_world("office"), (0.6, 0.6), (9.5, 4.5), cell=bad)
