"""Beyond the paper: races in several worlds side by side, from their folders.

    python analysis/race_by_world.py RACE [RACE ...] --out race_worlds.png

Each RACE is a folder written by `teseo-bullet race` (one world each, e.g. `--world gen:1000`).
One panel per race: steps to goal against training env steps (log x), mean ± std over its
seeds, Teseo's trials at their cumulative env steps, the shortest path and 1.25 × it marked;
then the table of env steps until 5 consecutive episodes reach the goal within 1.25 × the
shortest path, per world and method. Nothing is re-run.
"""

import argparse
import sys
from pathlib import Path


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("races", nargs="+", metavar="RACE", help="race folders written by 'teseo-bullet race'")
    parser.add_argument("--out", metavar="PNG", default="race_worlds.png",
                        help="output image, .png or .svg (default: race_worlds.png)")
    args = parser.parse_args(argv)
    prog = Path(sys.argv[0]).name
    from teseo_bullet import checks
    from teseo_bullet.errors import TeseoError

    try:
        from teseo_bullet.experiments.race import criterion_rows, format_table, read_race, worlds_figure_bytes
        from teseo_bullet.experiments.writer import atomic_write

        out = checks.output_file("--out", args.out, (".png", ".svg"))
        races = [read_race(r) for r in args.races]
        atomic_write(out, worlds_figure_bytes([(cfg, ev) for cfg, ev, _ in races], fmt=out.suffix[1:].lower()))
    except TeseoError as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return 2
    for cfg, ev, _ in races:
        print(f"{cfg.world}: shortest path {cfg.shortest_path_steps:.1f} steps, {cfg.seeds} seed(s), "
              f"{cfg.env_steps:,} training env steps")
        print(format_table(criterion_rows(ev, cfg), cfg))
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
