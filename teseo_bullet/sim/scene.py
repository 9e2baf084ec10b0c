"""A World's obstacles as static PyBullet bodies (mass 0), plus an optional visual floor.

The obstacles form as few static bodies as possible, each with a compound collision shape
of up to ``MAX_CHILDREN`` children (one box or cylinder per obstacle, in world order).
Bullet refreshes the bounding box of every collision object at every substep, static ones
included, so 27 separate bodies made a substep of the office cost ~28 us against ~10 us for
one compound body; rays and contacts are as exact either way. PyBullet's
``createCollisionShapeArray`` silently keeps only its first 16 children (measured with
pybullet 3.2.7: 17, 21 or 40 shapes give 16), hence the chunks, and the child count of
every body is checked after it is built.
Coloured visual shapes are separate bodies without collision shapes, created only when
something is rendered (:func:`add_visuals`), so a headless simulation never pays for them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from teseo_bullet.errors import WorldError
from teseo_bullet.sim.robot import OBSTACLE_COLLISION_GROUP, OBSTACLE_MASK

if TYPE_CHECKING:
    from pybullet_utils.bullet_client import BulletClient

    from teseo_bullet.world import Obstacle, World

# Colours by obstacle kind (rendering only).
KIND_RGBA = {
    "wall": (0.82, 0.80, 0.76, 1.0),
    "door_frame": (0.45, 0.30, 0.18, 1.0),
    "furniture": (0.55, 0.42, 0.30, 1.0),
    "box": (0.85, 0.55, 0.20, 1.0),
}
FLOOR_RGBA = (0.62, 0.64, 0.62, 1.0)
# The most children PyBullet keeps in one createCollisionShapeArray (see the module docstring).
MAX_CHILDREN = 16


@dataclass
class Scene:
    """The PyBullet side of a world."""

    bodies: tuple[int, ...]  # the static compound bodies: obstacles [16 k, 16 k + 16) are children of body k
    names: tuple[str, ...]  # obstacle names, in world order
    visuals: bool = False  # whether the coloured visual bodies exist yet


def _geometry(obstacle: Obstacle) -> tuple[str, list[float], float, float]:
    if obstacle.shape == "box":
        return "box", [0.5 * obstacle.size[0], 0.5 * obstacle.size[1], 0.5 * obstacle.height], 0.0, 0.0
    if obstacle.shape == "cylinder":
        return "cylinder", [0.0, 0.0, 0.0], 0.5 * obstacle.size[0], obstacle.height
    raise WorldError(f"obstacle {obstacle.name!r}.shape: unknown shape {obstacle.shape!r} (known: box, cylinder)")


def build_scene(client: BulletClient, world: World) -> Scene:
    """Create the static compound bodies of ``world``'s obstacles in ``client``.

    Every body is put in collision group ``OBSTACLE_COLLISION_GROUP`` with a mask holding
    the rays' group and the robot's, so both the range rays and the robot meet it (see
    robot.py). Raises ``RuntimeError`` if PyBullet dropped a child shape.
    """
    import pybullet

    kinds = {"box": pybullet.GEOM_BOX, "cylinder": pybullet.GEOM_CYLINDER}
    bodies = []
    for first in range(0, len(world.obstacles), MAX_CHILDREN):
        chunk = world.obstacles[first:first + MAX_CHILDREN]
        types, half, radii, lengths, positions, orientations = [], [], [], [], [], []
        for ob in chunk:
            shape, h, r, length = _geometry(ob)
            types.append(kinds[shape])
            half.append(h)
            radii.append(r)
            lengths.append(length)
            positions.append([ob.center[0], ob.center[1], 0.5 * ob.height])
            orientations.append(client.getQuaternionFromEuler([0.0, 0.0, ob.yaw]))
        col = client.createCollisionShapeArray(shapeTypes=types, halfExtents=half, radii=radii, lengths=lengths,
                                               collisionFramePositions=positions,
                                               collisionFrameOrientations=orientations)
        body = client.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=col, baseVisualShapeIndex=-1,
                                      basePosition=[0.0, 0.0, 0.0])
        built = len(client.getCollisionShapeData(body, -1))
        if built != len(chunk):  # an engine limit, not a user mistake: fail loudly, never lose an obstacle
            raise RuntimeError(f"PyBullet built {built} of {len(chunk)} collision shapes for obstacles "
                               f"{chunk[0].name!r}..{chunk[-1].name!r}")
        client.setCollisionFilterGroupMask(body, -1, OBSTACLE_COLLISION_GROUP, OBSTACLE_MASK)
        bodies.append(body)
    # The obstacles' group and mask share the rays' bit (robot.py), so Bullet's group/mask
    # filter lets two obstacle bodies collide with each other: walls and the door frames set
    # into them made 24 static-static contacts in the office, ~7 us per substep (measured).
    # Static bodies never need each other's contacts; disable every such pair explicitly.
    for i, a in enumerate(bodies):
        for b in bodies[i + 1:]:
            client.setCollisionFilterPair(a, b, -1, -1, 0)
    return Scene(bodies=tuple(bodies), names=tuple(ob.name for ob in world.obstacles))


def add_visuals(client: BulletClient, world: World, scene: Scene, *, floor: bool = True) -> None:
    """Coloured, collision-free copies of the obstacles (and the floor) for rendering; idempotent."""
    import pybullet

    if scene.visuals:
        return
    for k, ob in enumerate(world.obstacles):
        shape, h, r, length = _geometry(ob)
        rgba = KIND_RGBA.get(ob.kind, (0.6, 0.6, 0.6, 1.0))
        # Obstacles that touch or overlap share faces, which the renderer draws as speckles
        # (z-fighting); growing each visual copy by a distinct fraction of a millimetre
        # separates the faces. Visual only: the collision shapes are exact.
        grow = 0.0004 * (k + 1)
        if shape == "box":
            vis = client.createVisualShape(pybullet.GEOM_BOX, halfExtents=[h[0] + grow, h[1] + grow, h[2] + grow],
                                           rgbaColor=rgba)
        else:
            vis = client.createVisualShape(pybullet.GEOM_CYLINDER, radius=r + grow, length=length + 2 * grow,
                                           rgbaColor=rgba)
        client.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=-1, baseVisualShapeIndex=vis,
                               basePosition=[ob.center[0], ob.center[1], 0.5 * ob.height],
                               baseOrientation=client.getQuaternionFromEuler([0.0, 0.0, ob.yaw]))
    if floor:
        xmin, ymin, xmax, ymax = world.bounds
        half = [0.5 * (xmax - xmin) + 0.5, 0.5 * (ymax - ymin) + 0.5, 0.005]
        vis = client.createVisualShape(pybullet.GEOM_BOX, halfExtents=half, rgbaColor=FLOOR_RGBA)
        client.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=-1, baseVisualShapeIndex=vis,
                               basePosition=[0.5 * (xmin + xmax), 0.5 * (ymin + ymax), -0.005])
    scene.visuals = True


def nearest_obstacle(world: World, x: float, y: float) -> str:
    """Name of the obstacle nearest to the point (x, y) (for error messages); "" if none."""
    if not world.obstacles:
        return ""
    p = np.array([[x, y]])
    d = [float(ob.signed_distance(p)[0]) for ob in world.obstacles]
    return world.obstacles[int(np.argmin(d))].name
