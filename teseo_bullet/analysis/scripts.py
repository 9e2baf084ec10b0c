"""The shared command line of the figure scripts in ``analysis/`` (``python analysis/X.py DATASET --out PNG``)."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from teseo_bullet.errors import ConfigError, TeseoError


def run_figure_script(
    description: str,
    draw: Callable[[Any, argparse.Namespace], Any],
    *,
    add_arguments: Callable[[argparse.ArgumentParser], None] | None = None,
    default_out: str = "figure.png",
    argv: Sequence[str] | None = None,
) -> int:
    """Parse ``DATASET --out PNG [...]``, open the dataset, save what ``draw(ds, args)`` returns.

    ``draw`` returns a :class:`~teseo_bullet.analysis.figures.Drawn` (or a Figure). User mistakes
    are printed as one line and give exit status 2, as in ``teseo-bullet``.
    """
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("dataset", metavar="DATASET", help="dataset folder written by 'teseo-bullet run'")
    parser.add_argument("--out", metavar="PNG", default=None, help=f"output image (default: DATASET/report/{default_out})")
    parser.add_argument("--dpi", type=int, default=110, help="resolution (default: 110)")
    if add_arguments is not None:
        add_arguments(parser)
    args = parser.parse_args(argv)
    prog = Path(sys.argv[0]).name if argv is None else parser.prog
    try:
        import matplotlib

        matplotlib.use("Agg")
        from teseo_bullet.analysis.load import open_dataset

        if args.dpi <= 0:
            raise ConfigError(f"--dpi must be > 0, got {args.dpi}")
        ds = open_dataset(args.dataset)
        drawn = draw(ds, args)
        figure = getattr(drawn, "figure", drawn)
        out = Path(args.out) if args.out else Path(args.dataset) / "report" / default_out
        out.parent.mkdir(parents=True, exist_ok=True)
        figure.savefig(out, dpi=args.dpi, metadata={"Software": None})
    except TeseoError as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {out}")
    caption = getattr(drawn, "caption", None)
    if caption:
        print(caption)
    return 0
