"""Shortest collision-free paths for a disc robot in a :class:`~teseo_bullet.world.World`.

Used to measure a world (the office's shortest path must be 9–11 m, SPEC §1), to compare
learned trajectories with the best possible one, and to draw random free starts. Pure numpy:

1. an occupancy grid of the obstacles inflated by the robot's radius (exact signed distances
   to boxes and circles, so no polygonisation error) and by the world's bounds;
2. A* on the 8-connected grid (``heapq``), with an admissible octile heuristic;
3. line-of-sight shortcutting in continuous space, so the length approaches the Euclidean
   shortest path (the grid path alone would be up to ≈ 8 % longer).

The grid is built obstacle by obstacle, each evaluated only on the cells near it, so time
and memory grow with the number of cells and each obstacle's own footprint, never with
cells × obstacles; the grid itself is limited to :data:`MAX_GRID_CELLS` cells.
"""

from __future__ import annotations

import functools
import heapq
import math
from dataclasses import dataclass

import numpy as np

from teseo_bullet.errors import ConfigError, WorldError
from teseo_bullet.world import ROBOT_RADIUS, World

# Limits of the planner (docs/worlds.md, "Limits"): its grid step, and the cells of its grid
# (≈ 25 bytes each while A* runs: 100 MB at the limit, e.g. 100 × 100 m at 0.05 m).
MIN_CELL = 0.001  # m
MAX_CELL = 20.0  # m: a 20 km world (the largest a file may describe) in 4,000,000 cells
MAX_GRID_CELLS = 4_000_000
_SAMPLES_PER_CHUNK = 4096  # segment samples tested at once by the line-of-sight check
_FIRST_CHUNK = 64  # its first chunk (then doubling): most blocked segments are blocked early

_SQRT2 = math.sqrt(2.0)
_MOVES = [(1, 0, 1.0), (-1, 0, 1.0), (0, 1, 1.0), (0, -1, 1.0),
          (1, 1, _SQRT2), (1, -1, _SQRT2), (-1, 1, _SQRT2), (-1, -1, _SQRT2)]


class NoPathError(WorldError):
    """No collision-free path exists between the two points for a robot of that size."""


class GridTooLargeError(WorldError):
    """The world is too large for the planner's grid at the cell size asked for."""


@dataclass(frozen=True)
class PlanResult:
    """A shortest path: its length (m) and its vertices, (N, 2), from start to goal."""

    length: float
    points: np.ndarray


@dataclass(frozen=True)
class _Grid:
    x0: float  # centre of cell (0, 0)
    y0: float
    cell: float
    free: np.ndarray  # (ny, nx) bool

    def centre(self, iy: int, ix: int) -> tuple[float, float]:
        return (self.x0 + ix * self.cell, self.y0 + iy * self.cell)


def point_free(world: World, points: np.ndarray, robot_radius: float = ROBOT_RADIUS,
               clearance: float = 0.0) -> np.ndarray:
    """Whether a disc of ``robot_radius + clearance`` centred at each (N, 2) point is collision-free.

    The disc must also lie inside the world's bounds.
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    r = robot_radius + clearance
    xmin, ymin, xmax, ymax = world.bounds
    inside = ((pts[:, 0] - r >= xmin) & (pts[:, 0] + r <= xmax)
              & (pts[:, 1] - r >= ymin) & (pts[:, 1] + r <= ymax))
    # only obstacles closer than r matter: the distance query looks no further
    return inside & (world.signed_distance(pts, within=r) >= r)


def grid_shape(world: World, cell: float) -> tuple[int, int]:
    """(ny, nx) of the planner's grid over ``world`` at step ``cell`` (m), checked against the limits.

    Raises :class:`~teseo_bullet.errors.ConfigError` for a cell outside [MIN_CELL, MAX_CELL]
    and :class:`GridTooLargeError` (naming the smallest cell that fits) for a grid of more
    than :data:`MAX_GRID_CELLS` cells. Allocates nothing.
    """
    if not (isinstance(cell, (int, float)) and math.isfinite(cell) and MIN_CELL <= cell <= MAX_CELL):
        raise ConfigError(f"cell: expected a grid step from {MIN_CELL:g} to {MAX_CELL:g} m, got {cell!r}")
    xmin, ymin, xmax, ymax = world.bounds
    nx = max(1, int(math.floor((xmax - xmin) / cell)))
    ny = max(1, int(math.floor((ymax - ymin) / cell)))
    if nx * ny > MAX_GRID_CELLS:
        raise GridTooLargeError(
            f"{world.source}: bounds {list(world.bounds)} make a planner grid of {nx:,} x {ny:,} cells at "
            f"{cell:g} m (at most {MAX_GRID_CELLS:,}); use a cell of at least {smallest_cell(world):.3g} m")
    return ny, nx


def smallest_cell(world: World) -> float:
    """The smallest grid step (m, at least 0.05) whose grid over ``world`` stays within MAX_GRID_CELLS."""
    xmin, ymin, xmax, ymax = world.bounds
    need = math.sqrt((xmax - xmin) * (ymax - ymin) / MAX_GRID_CELLS) * 1.01
    return max(0.05, float(f"{need:.3g}"))


def _grid(world: World, inflate: float, cell: float) -> _Grid:
    ny, nx = grid_shape(world, cell)
    xmin, ymin, xmax, ymax = world.bounds
    x0 = xmin + 0.5 * ((xmax - xmin) - (nx - 1) * cell)  # centre the lattice in the bounds
    y0 = ymin + 0.5 * ((ymax - ymin) - (ny - 1) * cell)
    xs = x0 + cell * np.arange(nx)
    ys = y0 + cell * np.arange(ny)
    # the same test as point_free, cell by cell: the disc inside the bounds, no obstacle
    # closer than `inflate` (each obstacle evaluated only on the cells near it)
    inside = ((((xs - inflate) >= xmin) & ((xs + inflate) <= xmax))[None, :]
              & (((ys - inflate) >= ymin) & ((ys + inflate) <= ymax))[:, None])
    free = inside & (world.signed_distance_grid(xs, ys, within=inflate) >= inflate)
    return _Grid(x0, y0, cell, free)


def _nearest_free_cell(grid: _Grid, world: World, xy: tuple[float, float], inflate: float,
                       what: str) -> tuple[int, int]:
    """The free grid cell nearest ``xy`` that ``xy`` can see in a straight line."""
    ix = int(round((xy[0] - grid.x0) / grid.cell))
    iy = int(round((xy[1] - grid.y0) / grid.cell))
    ny, nx = grid.free.shape
    for ring in range(0, 4):  # the point itself is free, so a free cell is within a few cells
        best = None
        for jy in range(iy - ring, iy + ring + 1):
            for jx in range(ix - ring, ix + ring + 1):
                if 0 <= jx < nx and 0 <= jy < ny and grid.free[jy, jx]:
                    c = grid.centre(jy, jx)
                    d = math.hypot(c[0] - xy[0], c[1] - xy[1])
                    if (best is None or d < best[0]) and _visible(world, xy, c, inflate, grid.cell):
                        best = (d, (jy, jx))
        if best is not None:
            return best[1]
    raise NoPathError(f"{world.source}: {what} ({xy[0]:g}, {xy[1]:g}) is not free for a robot of radius "
                      f"{inflate:g} m (obstacle or bounds too close)")


def _astar(grid: _Grid, s: tuple[int, int], g: tuple[int, int]) -> list[tuple[int, int]] | None:
    # Flat Python lists, not numpy arrays, in the loop (indexing them is several times
    # faster), over the grid padded with a ring of blocked cells (no bounds tests). A flat
    # index orders cells as (row, column) does, so the heap pops them in the same order.
    ny, nx = grid.free.shape
    w = nx + 2
    padded = np.zeros((ny + 2, w), dtype=bool)
    padded[1:-1, 1:-1] = grid.free
    free = padded.ravel().tolist()
    cost = [math.inf] * len(free)
    parent = [-1] * len(free)  # flat index of the cell each cell was reached from
    moves = [(dy * w + dx, dy * w, dx, step) for dx, dy, step in _MOVES]
    gy, gx = g
    goal = (gy + 1) * w + gx + 1
    sqrt2_minus_2 = _SQRT2 - 2.0

    def h(k: int) -> float:  # octile distance: exact on an obstacle-free 8-grid
        iy, ix = divmod(k, w)
        dx, dy = abs(ix - 1 - gx), abs(iy - 1 - gy)
        return (dx + dy) + sqrt2_minus_2 * min(dx, dy)

    start = (s[0] + 1) * w + s[1] + 1
    cost[start] = 0.0
    heap = [(h(start), 0.0, start)]
    pop, push = heapq.heappop, heapq.heappush
    while heap:
        _, c, k = pop(heap)
        if c > cost[k]:
            continue
        if k == goal:
            break
        for off, off_y, off_x, step in moves:
            j = k + off
            if not free[j]:
                continue
            if off_y and off_x and not (free[k + off_x] and free[k + off_y]):
                continue  # no diagonal squeeze between two blocked cells
            nc = c + step
            if nc < cost[j]:
                cost[j] = nc
                parent[j] = k
                push(heap, (nc + h(j), nc, j))
    if not math.isfinite(cost[goal]):
        return None
    path = []
    k = goal
    while k >= 0:
        iy, ix = divmod(k, w)
        path.append((iy - 1, ix - 1))
        k = parent[k]
    return path[::-1]


def _visible(world: World, a: tuple[float, float] | np.ndarray, b: tuple[float, float] | np.ndarray,
             inflate: float, cell: float) -> bool:
    """Whether the straight segment a-b keeps a disc of radius ``inflate`` free everywhere.

    Sampled at a quarter of a cell; a sample spacing ``h`` can miss an intrusion of at most
    h²/(8·inflate) (a few 0.1 mm here), far below the grid's own resolution.
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    n = max(2, int(math.ceil(float(np.hypot(*(b - a))) / (0.25 * cell))) + 1)
    step = 1.0 / (n - 1)
    i, chunk = 0, _FIRST_CHUNK
    while i < n:  # in growing chunks from a, stopping at the first blocked sample
        # np.linspace(0, 1, n)[i:j], bit for bit, without building all of it
        t = np.arange(i, min(n, i + chunk), dtype=float) * step
        if i + len(t) == n:
            t[-1] = 1.0
        if not point_free(world, a + t[:, None] * (b - a), inflate).all():
            return False
        i, chunk = i + len(t), min(2 * chunk, _SAMPLES_PER_CHUNK)
    return True


def _shortcut(world: World, pts: np.ndarray, inflate: float, cell: float) -> np.ndarray:
    """Greedy line-of-sight smoothing: keep a vertex only where the straight line breaks."""
    # first pass, linear in the path: extend each segment while it stays visible
    keep = [0]
    i = 0
    for j in range(2, len(pts)):
        if not _visible(world, pts[i], pts[j], inflate, cell):
            i = j - 1
            keep.append(i)
    keep.append(len(pts) - 1)
    pts = pts[keep]
    # second pass on the few remaining vertices: from each, jump to the farthest visible one
    out = [0]
    i = 0
    while i < len(pts) - 1:
        # most long segments are blocked near their start: find those in one batch first
        early, _ = _first_chunk(world, pts[i], pts[i + 2:], inflate, cell)
        j = len(pts) - 1
        while j > i + 1 and (early[j - i - 2] or not _visible(world, pts[i], pts[j], inflate, cell)):
            j -= 1
        out.append(j)
        i = j
    pts = pts[out]
    return _tighten(world, pts, inflate, cell)


def _first_chunk(world: World, starts: np.ndarray, ends: np.ndarray, inflate: float,
                 cell: float) -> tuple[np.ndarray, np.ndarray]:
    """The first chunk of samples that ``_visible`` tests, for many segments at once.

    ``starts`` and ``ends`` are (M, 2) (or a start (2,) shared by all). Returns, per segment,
    whether one of those samples (the very same points) is blocked, so that the segment is
    not visible, and whether the chunk held all of its samples, so that a segment not
    blocked there is visible.
    """
    ends = np.asarray(ends, dtype=float).reshape(-1, 2)
    starts = np.broadcast_to(np.asarray(starts, dtype=float), ends.shape)
    if not len(ends):
        return np.zeros(0, dtype=bool), np.zeros(0, dtype=bool)
    k = _FIRST_CHUNK
    delta = ends - starts
    n = np.maximum(2, np.ceil(np.hypot(delta[:, 0], delta[:, 1]) / (0.25 * cell)).astype(np.int64) + 1)
    m = np.minimum(n, k)
    # t[j, i] = i / (n_j - 1) for the first m_j samples (the last of a short segment is 1.0),
    # then repeated: a duplicate sample changes nothing
    index = np.minimum(np.arange(k)[None, :], (m - 1)[:, None])
    t = index.astype(float) * (1.0 / (n - 1))[:, None]
    t[index == (n - 1)[:, None]] = 1.0
    samples = starts[:, None, :] + t[:, :, None] * delta[:, None, :]
    blocked = ~point_free(world, samples.reshape(-1, 2), inflate).reshape(len(ends), k).all(axis=1)
    return blocked, n <= k


def _tighten(world: World, pts: np.ndarray, inflate: float, cell: float, sweeps: int = 40) -> np.ndarray:
    """Pull the path taut like a string: slide each interior vertex towards the midpoint of
    its neighbours while both its segments stay free, and drop vertices that became useless.

    Shortcutting alone leaves vertices on grid cell centres around the arcs that a disc
    robot's shortest path follows round a corner; this removes most of that excess.
    """
    pts = pts.copy()
    for _ in range(sweeps):
        moved = False
        i = 1
        while i < len(pts) - 1:
            a, b = pts[i - 1], pts[i + 1]
            mid = 0.5 * (a + b)
            here = float(np.hypot(*(pts[i] - a)) + np.hypot(*(b - pts[i])))
            # candidates: towards the neighbours' midpoint, or sliding along either segment
            # (the latter frees a vertex stuck behind the corner it should hug), in this order
            moves = (pts[i] + lam * (target - pts[i]) for target in (mid, a, b) for lam in (0.5, 0.2, 0.05))
            cands = [c for c in moves if float(np.hypot(*(c - a)) + np.hypot(*(b - c))) < here - 1e-6]
            # the segments to test, a-b first, in one batch: exactly what _visible would say
            starts = np.array([a] + [a] * len(cands) + cands)
            ends = np.array([b] + cands + [b] * len(cands))
            blocked, whole = _first_chunk(world, starts, ends, inflate, cell)

            def visible(k: int) -> bool:
                return not blocked[k] and (bool(whole[k]) or _visible(world, starts[k], ends[k], inflate, cell))

            if visible(0):
                pts = np.delete(pts, i, axis=0)
                moved = True
                continue
            for k, cand in enumerate(cands, start=1):
                if visible(k) and visible(k + len(cands)):
                    pts[i] = cand
                    moved = True
                    break
            i += 1
        if not moved:
            break
    return pts


def shortest_path(world: World, start_xy: tuple[float, float], goal_xy: tuple[float, float], *,
                  robot_radius: float = ROBOT_RADIUS, clearance: float = 0.0, cell: float = 0.05) -> PlanResult:
    """Shortest collision-free path of a disc robot between two points.

    ``robot_radius + clearance`` inflates every obstacle; ``cell`` is the grid step (m).
    The result is within about one cell of the true Euclidean shortest path. Raises
    :class:`NoPathError` (a WorldError) when the two points are not connected.
    """
    inflate = robot_radius + clearance
    grid_shape(world, cell)  # within the limits before any work
    s_xy = (float(start_xy[0]), float(start_xy[1]))
    g_xy = (float(goal_xy[0]), float(goal_xy[1]))
    for what, xy in (("start", s_xy), ("goal", g_xy)):
        if not all(math.isfinite(v) for v in xy):
            raise ConfigError(f"shortest_path: {what}: expected finite coordinates, got {xy}")
        if not point_free(world, np.array([xy]), inflate)[0]:
            raise NoPathError(f"{world.source}: {what} ({xy[0]:g}, {xy[1]:g}) is not free for a robot "
                              f"of radius {inflate:g} m")
    if _visible(world, s_xy, g_xy, inflate, cell):
        d = math.hypot(g_xy[0] - s_xy[0], g_xy[1] - s_xy[1])
        return PlanResult(d, np.array([s_xy, g_xy]))
    grid = _grid(world, inflate, cell)
    s = _nearest_free_cell(grid, world, s_xy, inflate, "start")
    g = _nearest_free_cell(grid, world, g_xy, inflate, "goal")
    cells = _astar(grid, s, g)
    if cells is None:
        raise NoPathError(f"{world.source}: no collision-free path from ({s_xy[0]:g}, {s_xy[1]:g}) to "
                          f"({g_xy[0]:g}, {g_xy[1]:g}) for a robot of radius {inflate:g} m")
    pts = np.array([s_xy] + [grid.centre(iy, ix) for iy, ix in cells] + [g_xy])
    pts = _shortcut(world, pts, inflate, cell)
    length = float(np.hypot(*np.diff(pts, axis=0).T).sum())
    return PlanResult(length, pts)


def free_mask(world: World, xs: np.ndarray, ys: np.ndarray, robot_radius: float = ROBOT_RADIUS, *,
              reachable: bool = False, cell: float = 0.05) -> np.ndarray:
    """Where a robot of ``robot_radius`` could stand, on the grid ``meshgrid(xs, ys)``: (len(ys), len(xs)) bool.

    With ``reachable=True`` only the points connected to the world's start (through the
    8-connected planning grid of step ``cell``) count: this removes ground that lies inside
    the bounds but outside the walls, e.g. in a probe rectangle.
    """
    gx, gy = np.meshgrid(np.asarray(xs, dtype=float), np.asarray(ys, dtype=float))
    pts = np.column_stack([gx.ravel(), gy.ravel()])
    mask = point_free(world, pts, robot_radius)
    if reachable:
        mask &= _reachable(world, robot_radius, cell, pts)
    return mask.reshape(gx.shape)


@functools.lru_cache(maxsize=8)
def _component(world: World, robot_radius: float, cell: float) -> tuple[_Grid, np.ndarray]:
    """The planning grid and the cells connected to the world's start (cached per world)."""
    grid = _grid(world, robot_radius, cell)
    comp = np.zeros_like(grid.free)
    s = _nearest_free_cell(grid, world, world.start[:2], robot_radius, "start")
    ny, nx = grid.free.shape
    stack = [s]
    comp[s] = True
    while stack:  # flood fill with the planner's connectivity (diagonals need both sides free)
        iy, ix = stack.pop()
        for dx, dy, _ in _MOVES:
            jx, jy = ix + dx, iy + dy
            if 0 <= jx < nx and 0 <= jy < ny and grid.free[jy, jx] and not comp[jy, jx]:
                if dx and dy and not (grid.free[iy, jx] and grid.free[jy, ix]):
                    continue
                comp[jy, jx] = True
                stack.append((jy, jx))
    comp.setflags(write=False)
    return grid, comp


def _reachable(world: World, robot_radius: float, cell: float, pts: np.ndarray) -> np.ndarray:
    grid, comp = _component(world, float(robot_radius), float(cell))
    ny, nx = comp.shape
    ix = np.clip(np.rint((pts[:, 0] - grid.x0) / cell).astype(int), 0, nx - 1)
    iy = np.clip(np.rint((pts[:, 1] - grid.y0) / cell).astype(int), 0, ny - 1)
    # a free point whose nearest cell is blocked (it sits within half a cell of the
    # inflated boundary) takes any reachable neighbour cell
    ok = comp[iy, ix]
    for ddy in (-1, 0, 1):
        for ddx in (-1, 0, 1):
            ok |= comp[np.clip(iy + ddy, 0, ny - 1), np.clip(ix + ddx, 0, nx - 1)]
    return ok


def sample_free_start(world: World, region: str | tuple[float, float, float, float],
                      rng: np.random.Generator, robot_radius: float = ROBOT_RADIUS,
                      max_tries: int = 10_000) -> tuple[float, float, float]:
    """A random start pose (x, y, heading rad) uniform over the free, reachable part of a region.

    ``region`` is a region name of the world or a rectangle (xmin, ymin, xmax, ymax). The
    heading is uniform in [-π, π). Rejection sampling, deterministic for a given ``rng``.
    """
    rect = world.region(region) if isinstance(region, str) else tuple(float(v) for v in region)
    xmin, ymin, xmax, ymax = rect
    cell = smallest_cell(world)  # 0.05 m, or coarser for a world too large for that grid
    for _ in range(max_tries):
        x = float(rng.uniform(xmin, xmax))
        y = float(rng.uniform(ymin, ymax))
        heading = float(rng.uniform(-math.pi, math.pi))
        if point_free(world, np.array([[x, y]]), robot_radius)[0] and \
                free_mask(world, np.array([x]), np.array([y]), robot_radius, reachable=True, cell=cell)[0, 0]:
            return (x, y, heading)
    raise WorldError(f"{world.source}: region {region!r}: no free reachable point found in {max_tries} tries")
