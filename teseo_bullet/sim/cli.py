"""``teseo-bullet snapshot``: a headless 3-D picture of the robot in a world, as a PNG."""

from __future__ import annotations

import argparse
import math

from teseo_bullet.errors import ConfigError
from teseo_bullet.world import WORLD_CHOICES

VIEWS = ("overview", "follow", "top")


def parse_size(text: str) -> tuple[int, int]:
    """``"WxH"`` -> (W, H); raises :class:`ConfigError` naming ``--size``."""
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise ConfigError(f"--size: expected WIDTHxHEIGHT such as 960x720, got {text!r}") from None
    if not (16 <= w <= 4096 and 16 <= h <= 4096):
        raise ConfigError(f"--size: width and height must be in [16, 4096], got {text!r}")
    return w, h


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--world", default="office", help=f"{WORLD_CHOICES} (default: office)")
    parser.add_argument("--out", default="snapshot.png",
                        help="PNG file to write, in an existing folder (default: snapshot.png)")
    parser.add_argument("--size", default="960x720", help="image size WIDTHxHEIGHT, each 16 to 4096 (default: 960x720)")
    parser.add_argument("--view", default="overview", choices=VIEWS, help="camera (default: overview)")
    parser.add_argument("--pose", default=None, metavar="X,Y,HEADING_DEG",
                        help="robot pose (default: the world's start), inside the world's bounds and clear of "
                             "obstacles; the turret faces the goal")


def _parse_pose(text: str) -> tuple[float, float, float]:
    try:
        x, y, h = (float(v) for v in text.split(","))
    except ValueError:
        raise ConfigError(f"--pose: expected X,Y,HEADING_DEG such as 1.0,0.8,45, got {text!r}") from None
    if not all(math.isfinite(v) for v in (x, y, h)):
        raise ConfigError(f"--pose: numbers must be finite, got {text!r}")
    return x, y, math.radians(h)


def main(args: argparse.Namespace) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from teseo_bullet.sim.simulation import Simulation
    from teseo_bullet.sim.types import Pose
    from teseo_bullet.world import load_world

    from teseo_bullet import checks
    from teseo_bullet.errors import WorldError

    width, height = parse_size(args.size)
    out = checks.output_file("--out", args.out, (".png",))
    pose = _parse_pose(args.pose) if args.pose else None
    world = load_world(args.world)
    if pose is not None:
        try:
            world.with_start(pose)  # inside the bounds, the robot's disc clear of obstacles
        except WorldError as exc:
            raise ConfigError(f"--pose {args.pose}: {exc}") from None
    x, y, heading = pose if pose is not None else world.start
    with Simulation(world) as sim:
        turret = math.atan2(world.goal[1] - y, world.goal[0] - x)
        sim.reset(Pose(x, y, heading), turret)
        image = sim.render_rgb(width, height, view=args.view)
    plt.imsave(out, image)
    print(f"wrote {out} ({width}x{height}, {args.view} view of {world.name!r}, robot at "
          f"({x:.2f}, {y:.2f}), heading {math.degrees(heading):.0f} deg)")
    return 0
