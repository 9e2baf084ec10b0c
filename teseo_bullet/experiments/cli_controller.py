"""``teseo-bullet controller DATASET --run R --trial T --out FILE.npz``: one learner snapshot as a file.

Writes the learner of run R after trial T as ``Controller.save`` writes it (read it with
``teseo_bullet.learner.Controller.load``): copied from the dataset's file with
``--snapshots files``, recomputed by replaying the run's steps otherwise; either way checked
against the sha256 the manifest records. Needs no simulator.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from teseo_bullet import checks


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("dataset", type=Path, help="dataset folder (with manifest.json)")
    parser.add_argument("--run", type=int, required=True, help="run number (0-based): a complete run of the dataset")
    parser.add_argument("--trial", type=int, required=True,
                        help="trial number (1-based, at most the dataset's trials per run): the learner after it")
    parser.add_argument("--out", type=Path, required=True, help=".npz file to write, in an existing folder")


def main(args: argparse.Namespace) -> int:
    from teseo_bullet.errors import DatasetError
    from teseo_bullet.experiments.dataset import Dataset
    from teseo_bullet.experiments.snapshots import controller_from_bytes
    from teseo_bullet.experiments.writer import atomic_write

    out = checks.output_file("--out", args.out, (".npz",))
    ds = Dataset(args.dataset)
    try:  # the run and the trial are checked before any replay
        data = ds.snapshots(args.run, [args.trial])[args.trial]
    except DatasetError as exc:
        raise DatasetError(f"--run {args.run} --trial {args.trial}: {exc}") from None
    learner = controller_from_bytes(data, str(out))
    atomic_write(out, data)
    how = "copied from its file" if ds.snapshot_mode == "files" else "replayed from the recorded steps"
    print(f"wrote {out}: the learner of run {args.run} after trial {args.trial} ({how}; {learner.n_exemplars} "
          f"exemplars, {learner.n_modules} modules, {len(data)} bytes)")
    return 0
