"""Grid planner: analytic shortest paths, no-path cases, free masks, random free starts."""

from __future__ import annotations

import math

import numpy as np
import pytest

from teseo_bullet.errors import WorldError
from teseo_bullet.planning import NoPathError, free_mask, point_free, sample_free_start, shortest_path
from teseo_bullet.world import load_world, load_world_text

HEAD = """\
bounds = [0.0, 0.0, 10.0, 6.0]
[start]
x = 1.0
y = 1.0
heading_deg = 0.0
[goal]
x = 9.0
y = 1.0
"""


def _world(obstacles: str, name: str = "t"):
    return load_world_text(HEAD + obstacles, name)


def _ob(name: str, center, size=None, diameter=None) -> str:
    shape = f'size = [{size[0]}, {size[1]}]' if size else f'shape = "cylinder"\ndiameter = {diameter}'
    return f'[[obstacle]]\nname = "{name}"\nkind = "wall"\ncenter = [{center[0]}, {center[1]}]\n{shape}\n'


def _dense(points: np.ndarray, n: int = 400) -> np.ndarray:
    t = np.linspace(0.0, 1.0, n)[:, None]
    return np.concatenate([a + t * (b - a) for a, b in zip(points[:-1], points[1:])])


def test_straight_line_in_an_empty_world():
    w = _world("")
    plan = shortest_path(w, (1.0, 1.0), (9.0, 5.0))
    assert plan.length == pytest.approx(math.hypot(8.0, 4.0), abs=1e-12)
    np.testing.assert_array_equal(plan.points, [[1.0, 1.0], [9.0, 5.0]])


@pytest.mark.parametrize("cell", [0.05, 0.1])
def test_round_a_cylinder_matches_the_analytic_length(cell):
    # a disc of radius r round a cylinder of radius a: in configuration space a circle of
    # radius R = a + r; from S and G at distance d either side of its centre the shortest
    # path is two tangents of sqrt(d² - R²) and the arc between the tangent points
    r, a, d = 0.23, 0.5, 4.0
    w = load_world_text(HEAD.replace("y = 1.0", "y = 3.0") + _ob("c", (5.0, 3.0), diameter=2 * a), "t")
    R = a + r
    known = 2 * math.sqrt(d * d - R * R) + R * (math.pi - 2 * math.acos(R / d))
    plan = shortest_path(w, (1.0, 3.0), (9.0, 3.0), robot_radius=r, cell=cell)
    assert known - 1e-3 <= plan.length <= known + cell
    assert w.signed_distance(_dense(plan.points)).min() >= r - 1e-3


@pytest.mark.parametrize("cell", [0.05, 0.1])
def test_through_a_gap_in_a_wall_matches_the_analytic_length(cell):
    # wall x∈[4.9, 5.1] with a gap y∈[2, 3]: the path wraps round the two top corners of the
    # lower part, (4.9, 2) and (5.1, 2), each a circle of radius r in configuration space
    r = 0.23
    w = _world(_ob("low", (5.0, 1.0), size=(0.2, 2.0)) + _ob("high", (5.0, 4.5), size=(0.2, 3.0)))
    cx, cy = 4.9, 2.0
    dist = math.hypot(1.0 - cx, 1.0 - cy)
    toward_start = math.atan2(1.0 - cy, 1.0 - cx) % (2 * math.pi)
    tangent_angle = toward_start - math.acos(r / dist)
    known = 2 * (math.sqrt(dist * dist - r * r) + r * (tangent_angle - math.pi / 2)) + 0.2
    plan = shortest_path(w, (1.0, 1.0), (9.0, 1.0), robot_radius=r, cell=cell)
    assert known - 1e-3 <= plan.length <= known + cell
    assert plan.points[:, 1].max() < 3.0 - r  # it went through the gap, not round the top


def test_polygonal_l_corridor_with_a_point_robot_is_exact_within_a_cell():
    # a point robot (radius 0) from (1, 1) to (1, 5) round the end of a wall y∈[2.9, 3.1],
    # x∈[0, 6]: the shortest path touches the two corners (6, 2.9) and (6, 3.1)
    w = load_world_text(HEAD.replace("x = 9.0\ny = 1.0", "x = 1.0\ny = 5.0") + _ob("w", (3.0, 3.0), size=(6.0, 0.2)), "t")
    known = 2 * math.hypot(5.0, 1.9) + 0.2
    plan = shortest_path(w, (1.0, 1.0), (1.0, 5.0), robot_radius=0.0, cell=0.05)
    assert known - 1e-6 <= plan.length <= known + 0.05


def test_no_path_when_blocked_or_the_gap_is_too_narrow():
    wall = _ob("w", (5.0, 3.0), size=(0.2, 6.0))
    with pytest.raises(NoPathError, match="no collision-free path from \\(1, 1\\) to \\(9, 1\\)"):
        shortest_path(_world(wall), (1.0, 1.0), (9.0, 1.0))
    # a 0.4 m gap: too narrow for a 0.46 m robot, wide enough for a 0.3 m one
    gap = _ob("low", (5.0, 1.0), size=(0.2, 2.0)) + _ob("high", (5.0, 4.2), size=(0.2, 3.6))
    with pytest.raises(NoPathError):
        shortest_path(_world(gap), (1.0, 1.0), (9.0, 1.0), robot_radius=0.23)
    assert shortest_path(_world(gap), (1.0, 1.0), (9.0, 1.0), robot_radius=0.15).length > 8.0
    assert issubclass(NoPathError, WorldError)


def test_start_or_goal_not_free_is_an_error():
    w = _world(_ob("w", (5.0, 3.0), size=(1.0, 1.0)))
    with pytest.raises(NoPathError, match="goal \\(5, 3\\) is not free"):
        shortest_path(w, (1.0, 1.0), (5.0, 3.0))
    with pytest.raises(NoPathError, match="start \\(0.1, 1\\) is not free"):  # the disc leaves the bounds
        shortest_path(w, (0.1, 1.0), (9.0, 1.0))


def test_clearance_inflates_like_a_bigger_robot():
    w = _world(_ob("c", (5.0, 1.0), diameter=1.0))
    a = shortest_path(w, (1.0, 1.0), (9.0, 1.0), robot_radius=0.2, clearance=0.1)
    b = shortest_path(w, (1.0, 1.0), (9.0, 1.0), robot_radius=0.3)
    assert a.length == b.length
    np.testing.assert_array_equal(a.points, b.points)


def test_point_free_and_free_mask_are_exact():
    w = _world(_ob("c", (5.0, 3.0), diameter=1.0))
    # the disc (r = 0.23) fits where the centre is >= 0.73 m from the cylinder's axis, and
    # >= 0.23 m inside the bounds
    pts = np.array([[5.0 + 0.73, 3.0], [5.0 + 0.7299, 3.0], [0.23, 1.0], [0.2299, 1.0]])
    np.testing.assert_array_equal(point_free(w, pts, 0.23), [True, False, True, False])
    xs = np.linspace(0.0, 10.0, 101)
    ys = np.array([3.0])
    mask = free_mask(w, xs, ys, 0.23)
    assert mask.shape == (1, 101)
    expected = (np.abs(xs - 5.0) >= 0.73) & (xs >= 0.23) & (xs <= 10.0 - 0.23)
    np.testing.assert_array_equal(mask[0], expected)


def test_reachable_mask_drops_a_closed_room():
    # a closed 2 x 2 m room (four walls) away from the start: free inside, yet unreachable
    room = (_ob("n", (7.0, 5.0), size=(2.2, 0.1)) + _ob("s", (7.0, 3.0), size=(2.2, 0.1))
            + _ob("e", (8.05, 4.0), size=(0.1, 2.1)) + _ob("wst", (5.95, 4.0), size=(0.1, 2.1)))
    w = _world(room)
    xs, ys = np.array([7.0, 2.0]), np.array([4.0])
    assert free_mask(w, xs, ys).tolist() == [[True, True]]
    assert free_mask(w, xs, ys, reachable=True).tolist() == [[False, True]]


def test_sample_free_start_is_deterministic_free_and_inside_the_region():
    w = load_world("office")
    a = [sample_free_start(w, "office", np.random.default_rng(7)) for _ in range(3)]
    b = [sample_free_start(w, "office", np.random.default_rng(7)) for _ in range(3)]
    assert a == b  # same seed, same start, bit for bit
    rng = np.random.default_rng(1)
    starts = np.array([sample_free_start(w, "office", rng) for _ in range(100)])
    x0, y0, x1, y1 = w.regions["office"]
    assert ((starts[:, 0] >= x0) & (starts[:, 0] <= x1) & (starts[:, 1] >= y0) & (starts[:, 1] <= y1)).all()
    assert point_free(w, starts[:, :2]).all()
    assert ((starts[:, 2] >= -math.pi) & (starts[:, 2] < math.pi)).all()
    assert len({tuple(s) for s in starts}) == 100
    # the probe rectangle covers ground outside the office walls: never sampled
    probe = np.array([sample_free_start(w, "probe", rng) for _ in range(100)])
    outside = (probe[:, 0] > 4.5) & (probe[:, 1] < 3.5)
    assert not outside.any()
    with pytest.raises(WorldError, match="no region 'ofice'; did you mean 'office'"):
        sample_free_start(w, "ofice", rng)
