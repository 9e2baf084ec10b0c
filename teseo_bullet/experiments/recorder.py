"""Preallocated numpy column buffers for one run, turned into schema-checked Arrow tables."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pyarrow as pa

from teseo_bullet.errors import DatasetError
from teseo_bullet.experiments.writer import check_table


def _numpy_dtype(t: pa.DataType) -> np.dtype:
    if pa.types.is_string(t):
        return np.dtype(object)
    return np.dtype(t.to_pandas_dtype())


class Recorder:
    """Rows of one table, stored column-wise in preallocated numpy arrays.

    ``blocks`` names groups of consecutive float columns filled from one vector per row
    (e.g. ``{"situation": SITUATION_COLUMNS}`` takes the 40-vector as one array), so the
    hot loop does one slice assignment instead of 40 dictionary entries.
    Capacity doubles when full, so the initial capacity is only a hint.
    """

    def __init__(self, schema: pa.Schema, capacity: int = 1024, blocks: Mapping[str, Sequence[str]] | None = None):
        self.schema = schema
        self._blocks = {k: list(v) for k, v in (blocks or {}).items()}
        in_blocks = {c for cols in self._blocks.values() for c in cols}
        self._scalar_names = [f.name for f in schema if f.name not in in_blocks]
        self._expected_keys = set(self._scalar_names) | set(self._blocks)
        self._capacity = max(1, capacity)
        self._n = 0
        self._cols = {f.name: np.empty(self._capacity, _numpy_dtype(f.type)) for f in schema if f.name not in in_blocks}
        self._block_arrays = {k: np.empty((self._capacity, len(v)), np.float32) for k, v in self._blocks.items()}

    def __len__(self) -> int:
        return self._n

    def _grow(self) -> None:
        self._capacity *= 2
        for name, a in self._cols.items():
            b = np.empty(self._capacity, a.dtype)
            b[: self._n] = a[: self._n]
            self._cols[name] = b
        for name, a in self._block_arrays.items():
            b = np.empty((self._capacity, a.shape[1]), a.dtype)
            b[: self._n] = a[: self._n]
            self._block_arrays[name] = b

    def append(self, row: Mapping[str, object]) -> None:
        """Add one row: every scalar column by name, every block as a vector."""
        if row.keys() != self._expected_keys:
            missing = sorted(self._expected_keys - row.keys())
            extra = sorted(row.keys() - self._expected_keys)
            raise DatasetError(f"recorder row: missing columns {missing}, unknown columns {extra}")
        if self._n == self._capacity:
            self._grow()
        i = self._n
        for name in self._scalar_names:
            self._cols[name][i] = row[name]
        for name, a in self._block_arrays.items():
            v = np.asarray(row[name], dtype=np.float32)
            if v.shape != (a.shape[1],):
                raise DatasetError(f"recorder row: block {name!r} has shape {v.shape}, expected ({a.shape[1]},)")
            a[i] = v
        self._n += 1

    def column(self, name: str) -> np.ndarray:
        """A view of the recorded values of one column (scalar or block member)."""
        if name in self._cols:
            return self._cols[name][: self._n]
        for block, cols in self._blocks.items():
            if name in cols:
                return self._block_arrays[block][: self._n, cols.index(name)]
        raise KeyError(name)

    def table(self) -> pa.Table:
        """The recorded rows as an Arrow table with exactly the declared schema."""
        arrays = []
        for field in self.schema:
            values = self.column(field.name)
            if pa.types.is_string(field.type):
                arrays.append(pa.array(list(values), type=field.type))
            else:
                arrays.append(pa.array(values, type=field.type))
        table = pa.Table.from_arrays(arrays, schema=self.schema)
        check_table(table, self.schema, "recorder")
        return table
