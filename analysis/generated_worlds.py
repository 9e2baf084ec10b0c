"""A picture of generated worlds: seeds FIRST .. FIRST+COUNT-1 on one grid, each with its shortest path.

    python analysis/generated_worlds.py --out docs/figures/generated_worlds.png     # seeds 0-11

The figure of docs/worlds.md ("Generated worlds"). Each panel is one world as
``plotting.draw_world`` draws it, with the obstacles lower than the IR ring hatched, and the
planner's shortest path for the robot (radius 0.23 m, 0.1 m cells) with its length.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from matplotlib.figure import Figure
from matplotlib.patches import Polygon

from teseo_bullet.planning import shortest_path
from teseo_bullet.plotting import draw_world
from teseo_bullet.worldgen import generate_world

IR_HEIGHT = 0.67  # m: obstacles lower than the IR ring (docs/robot.md) are felt only by the bumpers


def generated_worlds_figure(first: int = 0, count: int = 12, ncols: int = 4, cell: float = 0.1) -> Figure:
    """One panel per generated world, seeds ``first`` .. ``first + count - 1``."""
    nrows = math.ceil(count / ncols)
    fig = Figure(figsize=(4.0 * ncols, 3.9 * nrows), layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=False).ravel()
    for ax, seed in zip(axes, range(first, first + count)):
        world = generate_world(seed)
        plan = shortest_path(world, world.start[:2], world.goal, cell=cell)
        draw_world(ax, world, legend_kinds=False)
        for ob in world.obstacles:
            if ob.height < IR_HEIGHT:
                ax.add_patch(Polygon(ob.footprint(), closed=True, fill=False, hatch="////", edgecolor="#333333",
                                     linewidth=0.0, zorder=2.5))
        ax.plot(plan.points[:, 0], plan.points[:, 1], linestyle="--", color="#555555", linewidth=1.0, zorder=3)
        kind = "room" if "room2" in world.regions else "corridor"
        ax.set_title(f"{world.name}: {kind}, path {plan.length:.1f} m", fontsize=10)
        ax.set_xlabel("")
        ax.set_ylabel("")
        ax.tick_params(labelsize=7)
    for ax in axes[count:]:
        ax.set_visible(False)
    return fig


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--first", type=int, default=0, help="first seed (default 0)")
    parser.add_argument("--count", type=int, default=12, help="number of worlds (default 12)")
    parser.add_argument("--out", type=Path, default=Path("generated_worlds.png"), help="PNG to write")
    parser.add_argument("--dpi", type=int, default=60, help="resolution (default 60: a small file for the docs)")
    args = parser.parse_args(argv)
    if args.first < 0 or args.count < 1:
        parser.error("--first must be >= 0 and --count >= 1")
    generated_worlds_figure(args.first, args.count).savefig(args.out, dpi=args.dpi)
    print(args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
