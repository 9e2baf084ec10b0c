"""Learner snapshots: the whole controller in one ``.npz`` file, no pickle (docs/learner.md).

Arrays hold the exemplars, modules, the trial's replay path, any decision awaiting its
learning step and each extension's keys; a JSON string (``meta``) holds the format name and
version, the config, the generator's state and scalars. A snapshot written with an extension
off has none of its keys; each part finds its own or starts fresh.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from teseo_bullet.errors import ConfigError, DatasetError
from teseo_bullet.learner.config import LearnerConfig
from teseo_bullet.learner.records import Pending

if TYPE_CHECKING:
    from teseo_bullet.learner.controller import Controller

SNAPSHOT_FORMAT = "teseo_bullet.learner.Controller"
SNAPSHOT_VERSION = 1


def save(ctl: Controller, path: str | os.PathLike[str]) -> None:
    """Write ``ctl`` to one ``.npz`` file (no pickle), atomically (via a temporary file)."""
    path = Path(path)
    st, p = ctl.store, ctl._pending
    n_e, n_m = st.n_e, st.n_m
    meta: dict[str, Any] = {
        "format": SNAPSHOT_FORMAT,
        "version": SNAPSHOT_VERSION,
        "config": ctl._config.to_dict(),
        "rng": _jsonable(ctl._rng.bit_generator.state),
        "pending": None if p is None else p.meta(),
    }
    arrays: dict[str, np.ndarray] = {
        "centres": st.centres[:n_e], "exemplar_module": st.ex_module[:n_e],
        "exemplar_judged": st.ex_judged[:n_e],
        "weights": st.weights[:n_e], "radius": st.radius[:n_e],
        "b": st.b[:n_m], "d": st.d[:n_m], "c": st.c[:n_m], "pa_deg": ctl.pa_deg,
        "path_module": np.array(ctl.path_module, dtype=np.int64),
        "path_action_deg": np.array(ctl.path_action, dtype=np.float64),
        "path_z": np.array(ctl.path_z, dtype=np.float64),
        "pending_x": np.zeros(0) if p is None else p.x,
        "pending_members": np.zeros(0, dtype=np.int64) if p is None else p.members,
        "pending_act": np.zeros(0) if p is None else p.act,
    }
    for part in ctl._parts:
        part.save(meta, arrays)
    arrays = {"meta": np.array(json.dumps(meta, allow_nan=True)), **arrays}
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=path.name + ".", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, **arrays)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def load(cls: type[Controller], path: str | os.PathLike[str]) -> Controller:
    """Read a snapshot written by :func:`save` into a ``cls``; it continues exactly as the saved
    one would.

    Raises ``DatasetError`` naming the file when it is missing or malformed.
    """
    path = Path(path)
    where = f"learner snapshot {path}"
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {key: data[key] for key in data.files}
    except FileNotFoundError:
        raise DatasetError(f"{where}: no such file") from None
    except (OSError, ValueError) as exc:
        raise DatasetError(f"{where}: not a readable .npz file ({exc})") from None
    required = ("meta", "centres", "exemplar_module", "weights", "b", "d", "c", "pa_deg", "path_module",
                "path_action_deg", "path_z", "pending_x", "pending_members", "pending_act")
    for key in required:
        if key not in arrays:
            raise DatasetError(f"{where}: missing array {key!r}")
    try:
        meta = json.loads(str(arrays["meta"]))
    except json.JSONDecodeError as exc:
        raise DatasetError(f"{where}: metadata is not JSON ({exc})") from None
    if meta.get("format") != SNAPSHOT_FORMAT or meta.get("version") != SNAPSHOT_VERSION:
        raise DatasetError(f"{where}: format {meta.get('format')!r} version "
                           f"{meta.get('version')!r}, expected {SNAPSHOT_FORMAT!r} {SNAPSHOT_VERSION}")
    config = LearnerConfig.from_dict(meta["config"], where=f"{where}: config")
    ctl = cls(config, _generator_from_state(meta["rng"], path))
    st = ctl.store
    try:
        ctl._load_arrays(arrays["centres"], arrays["exemplar_module"], arrays["weights"], arrays["b"],
                         arrays["d"], arrays["c"], arrays["pa_deg"], where=where)
    except ConfigError as exc:
        raise DatasetError(str(exc)) from None
    # Widths are stored too: they equal d[module] / u_radius by construction; trust the file's bits.
    radius = np.asarray(arrays["radius"], dtype=np.float64)
    if radius.shape != (st.n_e,):
        raise DatasetError(f"{where}: radius has shape {radius.shape}, expected ({st.n_e},)")
    st.radius[: st.n_e] = radius
    if "exemplar_judged" in arrays:   # absent in snapshots written before reclassify_elsewhere: none
        judged = np.asarray(arrays["exemplar_judged"])
        if judged.shape != (st.n_e,) or not np.issubdtype(judged.dtype, np.integer) or (judged.size and not (
                (judged >= -1).all() and (judged < st.n_m).all())):
            raise DatasetError(f"{where}: exemplar_judged has shape {judged.shape} or modules out of range")
        st.ex_judged[: st.n_e] = judged
    ctl.path_module = [int(v) for v in arrays["path_module"]]
    ctl.path_action = [float(v) for v in arrays["path_action_deg"]]
    ctl.path_z = [float(v) for v in arrays["path_z"]]
    if not (len(ctl.path_module) == len(ctl.path_action) == len(ctl.path_z)):
        raise DatasetError(f"{where}: path arrays differ in length")
    pend = meta.get("pending")
    if pend is not None:
        ctl._pending = Pending.from_snapshot(pend, arrays, "pending")
    for part in ctl._parts:
        part.load(ctl, meta, arrays, where)
    return ctl


def _jsonable(value: Any) -> Any:
    """Generator states hold Python ints (any size) and, for MT19937, an array: make them JSON."""
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return {"__ndarray__": value.tolist(), "dtype": str(value.dtype)}
    if isinstance(value, np.integer):
        return int(value)
    return value


def _from_jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        if "__ndarray__" in value:
            return np.asarray(value["__ndarray__"], dtype=value["dtype"])
        return {k: _from_jsonable(v) for k, v in value.items()}
    return value


def _generator_from_state(state: Any, path: Path) -> np.random.Generator:
    state = _from_jsonable(state)
    name = state.get("bit_generator") if isinstance(state, dict) else None
    if name not in ("PCG64", "PCG64DXSM", "Philox", "SFC64", "MT19937"):
        raise DatasetError(f"learner snapshot {path}: unknown bit generator {name!r}")
    bit_generator = getattr(np.random, name)()
    bit_generator.state = state
    return np.random.Generator(bit_generator)
