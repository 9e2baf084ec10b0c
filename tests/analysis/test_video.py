"""``teseo-bullet video``: a recorded trial replayed as frames (3-D scene or map), MP4 or GIF."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from tests.experiments.conftest import run_cli

iio = pytest.importorskip("imageio.v3")

ROOT = Path(__file__).resolve().parents[2]
SAMPLE = ROOT / "datasets" / "sample"  # 2 runs x 3 trials of 58 to 234 steps


def _steps(dataset: Path, run: int, trial: int) -> int:
    trials = pq.read_table(dataset / "trials.parquet").to_pandas()
    return int(trials[(trials["run"] == run) & (trials["trial"] == trial)]["steps"].iloc[0])


def _frames(path: Path) -> np.ndarray:
    return np.stack([f[..., :3] for f in iio.imiter(path)])


def _gif_milliseconds(path: Path) -> int:
    from PIL import Image, ImageSequence

    with Image.open(path) as im:
        return sum(int(frame.info["duration"]) for frame in ImageSequence.Iterator(im))


def _not_blank(frames: np.ndarray) -> None:
    for f in frames:
        assert f.std() > 10.0 and len(np.unique(f.reshape(-1, 3), axis=0)) > 8


@pytest.mark.parametrize("suffix,extra", [(".gif", ["--view", "top"]), (".mp4", ["--view", "follow"]),
                                          (".gif", ["--map"])])
def test_a_short_trial_gives_one_frame_per_pose(tmp_path, suffix, extra):
    out = tmp_path / f"v{suffix}"
    assert run_cli("video", str(SAMPLE), "--run", "0", "--trial", "3", "--size", "96x64",
                   "--fps", "5", "--quiet", "--out", str(out), *extra) == 0
    frames = _frames(out)
    n_poses = _steps(SAMPLE, 0, 3) + 1  # n steps -> n + 1 poses
    if suffix == ".gif" and "--map" not in extra:
        # Pillow merges a frame identical to the one before (the robot stood still, e.g. an
        # emergency stop) into it, adding up their durations: the timing is kept
        assert 0.8 * n_poses <= len(frames) <= n_poses
        assert _gif_milliseconds(out) == n_poses * 200  # GIF times are in 10 ms units: 5 fps is exact
    else:
        assert len(frames) == n_poses
    assert frames.shape[1:] == (64, 96, 3)
    _not_blank(frames)
    assert not (frames[0] == frames[-1]).all()  # the robot moved
    assert [p.name for p in tmp_path.iterdir()] == [out.name]  # no scratch file left


def test_the_gif_is_the_same_bytes_twice(tmp_path):
    for name in ("a.gif", "b.gif"):
        assert run_cli("video", str(SAMPLE), "--run", "0", "--trial", "3", "--map", "--size", "160x80",
                       "--quiet", "--out", str(tmp_path / name)) == 0
    assert (tmp_path / "a.gif").read_bytes() == (tmp_path / "b.gif").read_bytes()


def test_the_report_embeds_small_animations_of_the_first_and_last_trial(tmp_path):
    from teseo_bullet.analysis.report import build_report

    report = build_report(SAMPLE, tmp_path / "r", dpi=40)
    gifs = sorted((tmp_path / "r").glob("*.gif"))
    assert [g.name for g in gifs] == ["trial_0_1.gif", "trial_0_3.gif"] == sorted(p.name for p in report.animations.values())
    for g in gifs:
        assert g.stat().st_size <= 2 * 1024 * 1024
        assert len(_frames(g)) > 10
        assert f"]({g.name})" in report.markdown.read_text()
    assert report.html.read_text().count("data:image/gif;base64,") == 2
