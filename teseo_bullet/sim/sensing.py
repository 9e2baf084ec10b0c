"""Range sensing: ray geometry in pure numpy, one ``rayTestBatch`` per sensing event.

A :class:`RayPlan` fixes, once, every ray a sensing event casts: which sensor it belongs to,
its angle off the sensor's axis, where it starts and how long it is. Each event then only
rotates and translates those rays to the robot's pose (a few numpy expressions), casts them
all in one batch, and reduces the hits to one reading per sensor:

* infrared: one ray on the sensor's axis; the reading is the hit distance (not specular);
* sonar: ``sonar_rays`` rays spread evenly over the beam cone; a return whose incidence angle
  (between the reversed ray and the surface normal) exceeds ``specular_max_incidence`` is
  lost, as a specular echo that bounces away; the sonar reads the nearest surviving return
  in its cone, or its maximum range if none survives.

Distances are measured from the sensor, i.e. from the robot's surface. Rays are cast in the
collision group ``RAY_GROUP``, which the robot's collision mask leaves out (robot.py), so the
robot's own links are never tested: rays can start at the sensor itself without hitting the
robot, and a batch stays at its cheapest (rays starting within the robot's collision margin
cost PyBullet ~10x more per ray when the robot is tested).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from teseo_bullet.sim.config import SensingConfig
from teseo_bullet.sim.robot import RAY_GROUP, SensorRing

RayTestBatch = Callable[..., Sequence[tuple]]


@dataclass(frozen=True)
class RayPlan:
    """Every ray of one kind of sensing event, in the turret frame, precomputed."""

    sensor: np.ndarray  # (R,) int, index into the plan's sensor list of each ray
    origin_xy: np.ndarray  # (R, 2) ray origins (the sensor position) in the turret frame, m
    direction: np.ndarray  # (R,) ray directions in the turret frame, rad
    start: np.ndarray  # (R,) m from the sensor where the ray starts
    length: np.ndarray  # (R,) m from start to end
    z: np.ndarray  # (R,) m above the floor
    n_sensors: int

    @property
    def n_rays(self) -> int:
        """Rays in one batch."""
        return int(self.sensor.shape[0])

    def segments(self, x: float, y: float, turret: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """World ray starts (R, 3), ends (R, 3) and unit directions (R, 2) for the robot at (x, y, turret)."""
        c, s = np.cos(turret), np.sin(turret)
        ox = x + c * self.origin_xy[:, 0] - s * self.origin_xy[:, 1]
        oy = y + s * self.origin_xy[:, 0] + c * self.origin_xy[:, 1]
        ang = self.direction + turret
        ux, uy = np.cos(ang), np.sin(ang)
        end = self.start + self.length
        starts = np.empty((ox.shape[0], 3))
        ends = np.empty((ox.shape[0], 3))
        starts[:, 0] = ox + ux * self.start
        starts[:, 1] = oy + uy * self.start
        starts[:, 2] = self.z
        ends[:, 0] = ox + ux * end
        ends[:, 1] = oy + uy * end
        ends[:, 2] = self.z
        return starts, ends, np.stack([ux, uy], axis=1)

    def select(self, sensors: np.ndarray) -> RayPlan:
        """The sub-plan of the rays of the given sensor indices (a boolean mask over sensors)."""
        keep = sensors[self.sensor]
        return RayPlan(self.sensor[keep], self.origin_xy[keep], self.direction[keep], self.start[keep],
                       self.length[keep], self.z[keep], self.n_sensors)


def cone_offsets(cone: float, n_rays: int) -> np.ndarray:
    """Angles (rad) of ``n_rays`` rays spread evenly over a cone of full width ``cone``, centre ray included."""
    if n_rays == 1:
        return np.zeros(1)
    return np.linspace(-0.5 * cone, 0.5 * cone, n_rays)


def ring_plan(ring: SensorRing, offsets: np.ndarray, start: float, reach: float) -> RayPlan:
    """Rays for every sensor of a ring: ``offsets`` round each axis, from ``start`` to ``reach`` m."""
    n, m = len(ring.names), len(offsets)
    sensor = np.repeat(np.arange(n), m)
    return RayPlan(sensor=sensor, origin_xy=ring.xy[sensor], direction=ring.yaw[sensor] + np.tile(offsets, n),
                   start=np.full(n * m, start), length=np.full(n * m, reach - start),
                   z=np.full(n * m, ring.z), n_sensors=n)


def concat(a: RayPlan, b: RayPlan) -> RayPlan:
    """Both plans' rays in one batch; b's sensors are numbered after a's."""
    return RayPlan(np.concatenate([a.sensor, b.sensor + a.n_sensors]), np.concatenate([a.origin_xy, b.origin_xy]),
                   np.concatenate([a.direction, b.direction]), np.concatenate([a.start, b.start]),
                   np.concatenate([a.length, b.length]), np.concatenate([a.z, b.z]), a.n_sensors + b.n_sensors)


@dataclass(frozen=True)
class RayHits:
    """The raw result of one batch: per ray, hit or not, distance from the sensor, incidence cosine."""

    hit: np.ndarray  # (R,) bool
    distance: np.ndarray  # (R,) m from the sensor; start + length where nothing was hit
    cos_incidence: np.ndarray  # (R,) cosine of the angle between the reversed ray and the hit normal


def cast(plan: RayPlan, ray_test_batch: RayTestBatch, x: float, y: float, turret: float) -> RayHits:
    """Cast every ray of ``plan`` in ONE ``rayTestBatch`` call for the robot at (x, y, turret)."""
    starts, ends, unit = plan.segments(x, y, turret)
    results = ray_test_batch(starts.tolist(), ends.tolist(), collisionFilterMask=RAY_GROUP)
    n = plan.n_rays
    body = np.fromiter((r[0] for r in results), dtype=np.int64, count=n)
    fraction = np.fromiter((r[2] for r in results), dtype=np.float64, count=n)
    normal = np.array([r[4][:2] for r in results], dtype=np.float64).reshape(n, 2)
    hit = body >= 0
    distance = plan.start + np.where(hit, fraction, 1.0) * plan.length
    # Rays are horizontal; obstacles are upright boxes and cylinders, so the horizontal part
    # of the normal is the whole normal.
    cos_incidence = -(unit[:, 0] * normal[:, 0] + unit[:, 1] * normal[:, 1])
    return RayHits(hit, distance, cos_incidence)


def ir_readings(hits: RayHits, n_sensors: int, max_range: float) -> np.ndarray:
    """One reading per IR sensor (one ray each): the hit distance, or ``max_range``."""
    d = np.where(hits.hit, hits.distance, max_range)
    return np.minimum(d.reshape(n_sensors, -1).min(axis=1), max_range)


def sonar_readings(hits: RayHits, n_sensors: int, max_range: float, max_incidence: float) -> np.ndarray:
    """One reading per sonar: the nearest return in its cone within ``max_incidence``, else ``max_range``."""
    accepted = hits.hit & (hits.cos_incidence >= np.cos(max_incidence) - 1e-12)
    d = np.where(accepted, hits.distance, np.inf).reshape(n_sensors, -1).min(axis=1)
    return np.minimum(d, max_range)


def add_noise(ir: np.ndarray, sonar: np.ndarray, cfg: SensingConfig,
              rng: np.random.Generator | None) -> tuple[np.ndarray, np.ndarray]:
    """Noisy, range-clipped readings; ``rng=None`` gives the noiseless (still clipped) ones.

    Draw order is fixed (16 IR normals, then 16 sonar normals) so same seed, same readings.
    Readings at maximum range (nothing seen) stay there: noise models the range error of an
    echo, and "no echo" has none.
    """
    ir = ir.copy()
    sonar = sonar.copy()
    if rng is not None:
        e_ir = rng.standard_normal(ir.shape[0])
        e_sonar = rng.standard_normal(sonar.shape[0])
        seen_ir = ir < cfg.ir_max_range
        seen_sonar = sonar < cfg.sonar_max_range
        ir[seen_ir] += cfg.ir_noise_std * e_ir[seen_ir]
        sonar[seen_sonar] *= 1.0 + cfg.sonar_noise_rel * e_sonar[seen_sonar]
    return np.clip(ir, 0.0, cfg.ir_max_range), np.clip(sonar, cfg.sonar_min_range, cfg.sonar_max_range)


def bumper_mask(contacts: Sequence[tuple], x: float, y: float, n_arcs: int, tolerance: float) -> int:
    """Bit mask of the bumper arcs pressed by PyBullet contact points on the robot's base.

    Arc k covers world directions [(k - 1/2), (k + 1/2)) x 360/n_arcs degrees from the base
    centre, arc 0 centred on world +x, counter-clockwise; the base never rotates, so world
    and base directions agree. A contact counts when its distance is within ``tolerance``.
    """
    mask = 0
    width = 2.0 * np.pi / n_arcs
    for c in contacts:
        if c[8] > tolerance:  # contactDistance > 0: near, not touching
            continue
        px, py = c[5][0] - x, c[5][1] - y  # positionOnA, on the robot
        arc = int(np.floor((np.arctan2(py, px) + 0.5 * width) / width)) % n_arcs
        mask |= 1 << arc
    return mask


def arcs_facing(direction: float, n_arcs: int, half_angle: float) -> int:
    """Bit mask of the bumper arcs whose centre is less than ``half_angle`` (rad) off ``direction`` (world, rad).

    These are the arcs whose contact stops a move along ``direction``; an arc exactly
    ``half_angle`` off (beside the robot, at the default 90 deg) does not count, and a
    ``half_angle`` of pi or more selects every arc.
    """
    if half_angle >= np.pi:
        return (1 << n_arcs) - 1
    width = 2.0 * np.pi / n_arcs
    rel = (np.arange(n_arcs) * width - direction + np.pi) % (2.0 * np.pi) - np.pi
    mask = 0
    for k in np.flatnonzero(np.abs(rel) < half_angle - 1e-9):
        mask |= 1 << int(k)
    return mask


class GuardRays:
    """The emergency routine's view of one travel direction: the facing sensors' rays and bumper arcs.

    The turret does not turn while the base translates, so the rays' offsets from the base
    centre are computed once per translation; each check (>= 10 Hz) then only adds the base
    position in plain Python, which for the handful of facing rays is several times cheaper
    than the general numpy path.
    """

    def __init__(self, plan: RayPlan, turret: float, sonar_from: int, cfg: SensingConfig, stop_arcs: int,
                 swept: tuple[np.ndarray, tuple[float, float], float] | None = None) -> None:
        self.stop_arcs = stop_arcs  # bumper arcs facing the travel direction (see arcs_facing)
        starts, ends, unit = plan.segments(0.0, 0.0, turret)
        self.starts = [tuple(p) for p in starts.tolist()]
        self.ends = [tuple(p) for p in ends.tolist()]
        self.unit = [tuple(u) for u in unit.tolist()]
        self.begin = plan.start.tolist()
        # swept = (per ray: a side ray?, the travel direction's unit vector, the swept path's half
        # width): a side ray reads only hit points inside the path the disc sweeps
        # (MotionConfig.side_*). Kept as (index, start x, y, unit x, y, begin) of the side rays
        # only, so a plan without them costs the checks nothing.
        self.side_rays: list[tuple[int, float, float, float, float, float]] = []
        if swept is not None:
            is_side, self.travel, self.half_width = swept
            self.side_rays = [(i, *self.starts[i][:2], *self.unit[i], self.begin[i])
                              for i in np.flatnonzero(is_side).tolist()]
        self.length = plan.length.tolist()
        self.is_sonar = (plan.sensor >= sonar_from).tolist()
        self.cos_max = float(np.cos(cfg.specular_max_incidence)) - 1e-12
        self.sonar_min = cfg.sonar_min_range

    @property
    def n_rays(self) -> int:
        """Rays per check."""
        return len(self.starts)

    def readings(self, ray_test_batch: RayTestBatch, x: float, y: float) -> list[float]:
        """Each facing ray's reading (m), as its sensor would give it; inf where it reads nothing."""
        if not self.starts:
            return []
        results = ray_test_batch([(x + a, y + b, z) for a, b, z in self.starts],
                                 [(x + a, y + b, z) for a, b, z in self.ends],
                                 collisionFilterMask=RAY_GROUP)
        out = []
        for r, begin, length, sonar, (ux, uy) in zip(results, self.begin, self.length, self.is_sonar, self.unit, strict=True):
            d = float("inf") if r[0] < 0 else begin + r[2] * length
            if sonar and (d < self.sonar_min or -(ux * r[4][0] + uy * r[4][1]) < self.cos_max):
                d = float("inf")  # a sonar neither reads under its minimum range nor hears a specular loss
            out.append(d)
        for i, sx, sy, ux, uy, begin in self.side_rays:
            d = out[i]
            if d < float("inf"):
                px, py = sx + ux * (d - begin), sy + uy * (d - begin)   # the hit, from the robot's centre
                tx, ty = self.travel
                if not (abs(tx * py - ty * px) < self.half_width and tx * px + ty * py > 0.0):
                    out[i] = float("inf")  # beside the swept path: the move passes it
        return out

    def nearest(self, ray_test_batch: RayTestBatch, x: float, y: float) -> float:
        """Nearest reading (m) of the facing sensors, as their own reduction would give it; inf if none."""
        return min(self.readings(ray_test_batch, x, y), default=float("inf"))
