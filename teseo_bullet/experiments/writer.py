"""Parquet encoding with fixed settings, and atomic file writes (temporary name, then rename).

Workers encode a run's tables to bytes with :func:`parquet_bytes`; the driver writes those
bytes with :func:`atomic_write`. Because the encoding settings are fixed here and nothing
time- or host-dependent goes into the file, the same rows give the same bytes whichever
process (or Ray node) encoded them.
"""

from __future__ import annotations

import hashlib
import io
import os
from dataclasses import dataclass
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from teseo_bullet.errors import DatasetError
from teseo_bullet.experiments.schema import float_columns

#: Prefix of temporary files; anything starting with it is debris of an interrupted write.
TMP_PREFIX = ".tmp-"

# Fixed Parquet settings, chosen by measuring recorded runs (datasets/README.md, "Size"):
# zstd 19 with byte-stream-split floats is the smallest; the Arrow schema is not stored
# (Parquet's own logical types already read back as exactly our schema, and the stored copy
# costs ~6 bytes/step); min/max statistics only on the columns readers filter on.
PARQUET_VERSION = "2.6"
COMPRESSION = "zstd"
COMPRESSION_LEVEL = 19
STATISTICS_COLUMNS = ("run", "trial", "step", "phase", "goal_id")
#: a steps file's row group holds whole trials and at most this many rows (unless one trial
#: alone is longer): small runs are one group; long ones split so trial filters skip groups.
ROW_GROUP_ROWS = 4096


@dataclass(frozen=True)
class FileEntry:
    """What the manifest records about one written file."""

    rows: int | None  # None for non-tabular files (controller snapshots)
    bytes: int
    sha256: str

    def to_dict(self) -> dict:
        return {"rows": self.rows, "bytes": self.bytes, "sha256": self.sha256}


def sha256_bytes(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def sha256_file(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def check_table(table: pa.Table, schema: pa.Schema, what: str) -> None:
    """Raise unless ``table`` has exactly ``schema`` (names, order, types, nullability)."""
    if not table.schema.equals(schema, check_metadata=False):
        raise DatasetError(f"{what}: table does not match the declared schema: {table.schema} != {schema}")
    for field in schema:
        if not field.nullable and table.column(field.name).null_count:
            raise DatasetError(f"{what}: column {field.name!r} has nulls but is declared non-nullable")


def _options(schema: pa.Schema) -> dict:
    floats = set(float_columns(schema))
    return dict(
        version=PARQUET_VERSION,
        compression=COMPRESSION,
        compression_level=COMPRESSION_LEVEL,
        # Floats: byte-stream-split then zstd (smaller than dictionary or plain for sensor
        # values); strings, ints and bools: dictionary (few distinct values).
        use_dictionary=[f.name for f in schema if f.name not in floats],
        column_encoding={name: "BYTE_STREAM_SPLIT" for name in floats},
        write_statistics=[c for c in STATISTICS_COLUMNS if c in schema.names],
        store_schema=False,
    )


def parquet_bytes(table: pa.Table, schema: pa.Schema, what: str) -> bytes:
    """Encode ``table`` (checked against ``schema``) as Parquet, one row group."""
    return write_row_groups([table], schema, what)


def write_row_groups(groups: list[pa.Table], schema: pa.Schema, what: str) -> bytes:
    """Encode tables (each checked against ``schema``) as one Parquet file, one row group each.

    Row groups carry min/max statistics, so a reader filtering on e.g. ``trial`` skips the
    groups that cannot match.
    """
    buf = io.BytesIO()
    with pq.ParquetWriter(buf, schema, **_options(schema)) as writer:
        for table in groups:
            check_table(table, schema, what)
            writer.write_table(table, row_group_size=max(1, table.num_rows))
    return buf.getvalue()


def parquet_rows(data: bytes) -> int:
    """Row count of Parquet ``data`` from its footer."""
    return pq.ParquetFile(io.BytesIO(data)).metadata.num_rows


def atomic_write(path: Path, data: bytes, *, rows: int | None = None) -> FileEntry:
    """Write ``data`` to ``path`` via a temporary file in the same folder, fsync, rename.

    A reader (or a resumed run) sees either no file or the whole file, never a torn one.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f"{TMP_PREFIX}{path.name}.{os.getpid()}")
    with open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
    return FileEntry(rows=rows, bytes=len(data), sha256=sha256_bytes(data))


def remove_debris(root: Path) -> int:
    """Delete temporary files left by interrupted writes under ``root``; return how many."""
    n = 0
    for p in root.rglob(f"{TMP_PREFIX}*"):
        if p.is_file():
            p.unlink()
            n += 1
    return n
