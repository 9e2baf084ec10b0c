"""``teseo-bullet world``: check a world file, print a summary, draw its map, export it as GLB."""

from __future__ import annotations

import argparse
from collections import Counter
from pathlib import Path

from teseo_bullet import checks
from teseo_bullet.checks import MAX_ROBOT_RADIUS
from teseo_bullet.errors import ConfigError, TeseoError
from teseo_bullet.nomad import ROBOT_RADIUS_M
from teseo_bullet.planning import MAX_CELL, MAX_GRID_CELLS, MIN_CELL


def configure(parser: argparse.ArgumentParser) -> None:
    """Add the command's arguments."""
    parser.add_argument("world", nargs="?", default="office", metavar="NAME_OR_PATH",
                        help="a built-in world name, gen:N (the generated world of seed N), a .toml world file "
                             "(default: office; the limits on its numbers: docs/worlds.md, 'Limits'), or 'generate' "
                             "to write a generated world file")
    parser.add_argument("--map", metavar="PNG", type=Path,
                        help="write a top-down map with the shortest path (.png, .pdf or .svg, in an existing folder)")
    parser.add_argument("--glb", metavar="FILE", type=Path, help="write the world as a binary glTF (GLB) scene (.glb)")
    parser.add_argument("--list", action="store_true", help="list the built-in worlds and exit")
    parser.add_argument("--toml", metavar="FILE", type=Path,
                        help="write the flattened, self-contained world file (what a dataset stores; .toml)")
    parser.add_argument("--robot-radius", type=float, default=None, metavar="M",
                        help=f"robot radius for the shortest path, 0 to {MAX_ROBOT_RADIUS:g} m (default {ROBOT_RADIUS_M:g} m)")
    parser.add_argument("--cell", type=float, default=0.05, metavar="M",
                        help=f"planner grid step, {MIN_CELL:g} to {MAX_CELL:g} m (default 0.05 m); the grid may have "
                             f"at most {MAX_GRID_CELLS:,} cells")
    gen = parser.add_argument_group("world generate", "teseo-bullet world generate --seed N [--out FILE]; "
                                    "or --seed N --count K --map PNG: a picture of worlds N .. N+K-1")
    gen.add_argument("--seed", type=int, default=None, metavar="N", help="seed of the generated world (an integer >= 0)")
    gen.add_argument("--out", type=Path, default=None, metavar="FILE",
                     help="write the world file here (refused if it exists; default: print it)")
    gen.add_argument("--count", type=int, default=None, metavar="K",
                     help="with --map: draw K generated worlds from --seed on, each with its shortest path")
    gen.add_argument("--dpi", type=int, default=70, help="resolution of the generate --map picture (default 70)")


def main(args: argparse.Namespace) -> int:
    """Validate the world, print its summary and write the requested files."""
    import math

    from teseo_bullet._resources import builtin_worlds
    from teseo_bullet.planning import GridTooLargeError, NoPathError, grid_shape, shortest_path
    from teseo_bullet.world import ROBOT_RADIUS, load_world

    if args.world == "generate":
        return _generate(args)
    if args.seed is not None or args.out is not None or args.count is not None:
        raise TeseoError("--seed, --out and --count belong to 'teseo-bullet world generate --seed N [--out FILE]'")
    if args.list:
        for name in builtin_worlds():
            w = load_world(name)
            print(f"{name:14s} {w.description}")
        return 0
    radius = ROBOT_RADIUS if args.robot_radius is None else args.robot_radius
    checks.number("--robot-radius", radius, 0.0, MAX_ROBOT_RADIUS)
    checks.number("--cell", args.cell, MIN_CELL, MAX_CELL)
    for option, path, suffixes in (("--map", args.map, checks.FIGURE_SUFFIXES), ("--glb", args.glb, (".glb",)),
                                   ("--toml", args.toml, (".toml",))):
        if path is not None:
            checks.output_file(option, path, suffixes)
    world = load_world(args.world)
    try:
        grid_shape(world, args.cell)
    except GridTooLargeError as exc:
        raise ConfigError(f"--cell {args.cell:g}: {exc}") from None
    kinds = Counter(ob.kind for ob in world.obstacles)
    x, y, heading = world.start
    print(f"world      {world.name}  ({world.source})")
    if world.description:
        print(f"           {world.description}")
    print(f"sha256     {world.sha256}")
    print(f"bounds     x∈[{world.bounds[0]:g}, {world.bounds[2]:g}] y∈[{world.bounds[1]:g}, {world.bounds[3]:g}] m")
    print(f"obstacles  {len(world.obstacles)}: " + ", ".join(f"{n} {k}" for k, n in sorted(kinds.items())))
    print(f"start      x={x:g} y={y:g} heading={math.degrees(heading):g}°")
    print(f"goal       x={world.goal[0]:g} y={world.goal[1]:g} radius={world.goal_radius:g} m")
    if world.regions:
        print("regions    " + ", ".join(f"{k} {list(v)}" for k, v in world.regions.items()))
    path = None
    try:
        plan = shortest_path(world, world.start[:2], world.goal, robot_radius=radius, cell=args.cell)
        path = plan.points
        print(f"shortest   {plan.length:.2f} m for a robot of radius {radius:g} m "
              f"(straight line {math.dist(world.start[:2], world.goal):.2f} m)")
    except NoPathError as exc:
        print(f"shortest   none: {exc}")
    if args.map is not None:
        from teseo_bullet.plotting import plot_world

        title = f"{world.name}" + (f" — shortest path {plan.length:.2f} m" if path is not None else "")
        fig = plot_world(world, path=path, title=title)
        _write(args.map, lambda p: fig.savefig(p, dpi=120))
        print(f"map        {args.map}")
    if args.glb is not None:
        _write(args.glb, world.export_glb)
        print(f"glb        {args.glb}")
    if args.toml is not None:
        _write(args.toml, lambda p: Path(p).write_text(world.to_toml(), encoding="utf-8"))
        print(f"toml       {args.toml}")
    return 0


def _write(path: Path, writer) -> None:  # noqa: ANN001 - a callable taking the path
    writer(path)  # the path was checked (checks.output_file) before any work


def _generate(args: argparse.Namespace) -> int:
    """``world generate``: print the generated world file of ``--seed``, or write it to ``--out``."""
    import os
    import sys
    import tempfile

    from teseo_bullet.worldgen import generate_toml

    if args.seed is None or args.seed < 0:
        raise TeseoError("generate: --seed N is required, with N an integer >= 0"
                         + (f" (got {args.seed})" if args.seed is not None else ""))
    if args.map is not None or args.count is not None:
        return _generate_map(args)
    if args.out is not None and (args.out.exists() or args.out.is_symlink()):
        raise TeseoError(f"{args.out}: already exists; nothing written (remove it or choose another --out)")
    text = generate_toml(args.seed)
    if args.out is None:
        sys.stdout.write(text)
        return 0
    folder = args.out.parent
    if not folder.is_dir():
        raise TeseoError(f"{args.out}: the folder {folder} does not exist")
    # atomically: a temporary file in the same folder, then a hard link that refuses to clobber
    fd, tmp = tempfile.mkstemp(prefix=f".{args.out.name}.", suffix=".tmp", dir=folder)
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as f:
            f.write(text)
        try:
            os.link(tmp, args.out)
        except FileExistsError:
            raise TeseoError(f"{args.out}: already exists; nothing written (remove it or choose another --out)") from None
        except OSError:  # a file system without hard links: a rename, after the check above
            os.replace(tmp, args.out)
    finally:
        if os.path.lexists(tmp):
            os.unlink(tmp)
    print(f"world      gen-{args.seed} -> {args.out}")
    return 0


def _generate_map(args: argparse.Namespace) -> int:
    """``world generate --seed N --count K --map PNG``: worlds N .. N+K-1 on one picture."""
    import math

    from teseo_bullet.planning import NoPathError, shortest_path
    from teseo_bullet.plotting import plot_world_grid
    from teseo_bullet.worldgen import IR_RING_HEIGHT, generate_world

    count = 1 if args.count is None else args.count
    if args.map is None or args.out is not None:
        raise TeseoError("generate: --count K goes with --map PNG (a picture), not with --out")
    if not 1 <= count <= 100:
        raise TeseoError(f"generate: --count expected an integer in [1, 100], got {count}")
    if not (math.isfinite(args.cell) and args.cell > 0) or args.dpi < 1:
        raise TeseoError(f"generate: --cell must be > 0 m and --dpi >= 1, got {args.cell} and {args.dpi}")
    worlds, paths, titles = [], [], []
    for seed in range(args.seed, args.seed + count):
        world = generate_world(seed)
        kind = "room" if "room2" in world.regions else "corridor"
        try:
            plan = shortest_path(world, world.start[:2], world.goal, cell=args.cell)
            paths.append(plan.points)
            titles.append(f"{world.name}: {kind}, path {plan.length:.1f} m")
        except NoPathError:  # pragma: no cover - every generated world has a path
            paths.append(None)
            titles.append(f"{world.name}: {kind}, no path")
        worlds.append(world)
    fig = plot_world_grid(worlds, paths=paths, titles=titles, ncols=min(4, count), hatch_below=IR_RING_HEIGHT)
    _write(args.map, lambda p: fig.savefig(p, dpi=args.dpi))
    print(f"map        {args.map} (gen-{args.seed} .. gen-{args.seed + count - 1})")
    return 0
