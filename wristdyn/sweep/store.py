"""The results folder of a sweep: partitioned Parquet, written so nothing is lost.

Layout of ``OUT``::

    OUT/manifest.json                 spec, its digest, seed, chunking, code version, columns
    OUT/data/chunk-000000.parquet     one partition per finished chunk
    OUT/data/chunk-000001.parquet     ...

A partition is written under a hidden temporary name in the same folder, flushed to disk
and renamed into place (``os.replace``), so it is either absent or complete; readers
(``pyarrow.dataset``) skip hidden files. A chunk counts as finished when its partition
exists and its footer says it holds the chunk's row count; a rerun of the same spec
computes only the chunks that are not finished (and removes the temporary file a killed
writer left). One sweep process writes a folder at a time. A manifest of a different
spec in the same folder is an error (the results would mix).
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import tempfile
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import IO, Any

import pyarrow as pa
import pyarrow.parquet as pq

from wristdyn.exceptions import SpecError, WristdynError
from wristdyn.sweep.plan import Chunk

_PART = re.compile(r"^chunk-(\d{6,})\.parquet$")
MANIFEST_FORMAT = 1


def code_version() -> str:
    """``git describe --always --dirty`` of the wristdyn checkout, else the package
    version (``wristdyn <version>``)."""
    here = Path(__file__).resolve().parent
    try:
        proc = subprocess.run(
            ["git", "describe", "--always", "--dirty", "--tags"],
            cwd=here,
            capture_output=True,
            text=True,
            timeout=10,
            check=False,
        )
        if proc.returncode == 0 and proc.stdout.strip():
            return f"git {proc.stdout.strip()}"
    except (OSError, subprocess.SubprocessError):
        pass
    from importlib.metadata import PackageNotFoundError, version

    try:
        return f"wristdyn {version('wristdyn')}"
    except PackageNotFoundError:  # pragma: no cover - running from an uninstalled tree
        return "wristdyn (unknown version)"


def atomic_write(path: Path, write: Callable[[IO[bytes]], None]) -> None:
    """Write a file through a hidden temporary sibling, fsync, then ``os.replace``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


class ResultStore:
    """The results folder ``out`` of one sweep (module docstring)."""

    def __init__(self, out: str | Path) -> None:
        self.out = Path(out)
        self.data = self.out / "data"
        self.manifest_path = self.out / "manifest.json"

    def chunk_path(self, chunk_id: int) -> Path:
        """Path of a chunk's partition."""
        return self.data / f"chunk-{chunk_id:06d}.parquet"

    def finished(self, chunks: Iterable[Chunk]) -> set[int]:
        """Ids of the chunks whose partition exists with the right number of rows."""
        present: dict[int, Path] = {}
        if self.data.is_dir():
            for p in self.data.iterdir():
                m = _PART.match(p.name)
                if m:
                    present[int(m.group(1))] = p
        done = set()
        for c in chunks:
            path = present.get(c.id)
            if path is None:
                continue
            try:
                if pq.read_metadata(path).num_rows == c.size:
                    done.add(c.id)
            except (OSError, pa.ArrowInvalid):
                continue  # unreadable: recompute (the rename makes this unlikely)
        return done

    def write_chunk(self, chunk: Chunk, table: pa.Table, metadata: dict[str, str]) -> Path:
        """Write a chunk's rows atomically; returns the partition path."""
        if table.num_rows != chunk.size:
            raise WristdynError(
                f"chunk {chunk.id}: {table.num_rows} rows, expected {chunk.size}; not written"
            )
        meta = dict(table.schema.metadata or {})
        meta.update({k.encode(): v.encode() for k, v in metadata.items()})
        table = table.replace_schema_metadata(meta)
        path = self.chunk_path(chunk.id)
        atomic_write(path, lambda fh: pq.write_table(table, fh))
        return path

    def read_manifest(self) -> dict[str, Any] | None:
        """The manifest, or None when the folder has none."""
        if not self.manifest_path.exists():
            return None
        try:
            return dict(json.loads(self.manifest_path.read_text()))
        except (OSError, ValueError) as exc:
            raise WristdynError(f"{self.manifest_path}: unreadable manifest ({exc})") from exc

    def prepare(self, manifest: dict[str, Any]) -> bool:
        """Create the folder and write the manifest, or check the one there is of the same
        spec. Returns True when resuming. Raises :class:`SpecError` for another spec."""
        old = self.read_manifest()
        if old is not None:
            for stale in self.data.glob(".chunk-*.tmp"):  # a writer killed mid-write
                stale.unlink(missing_ok=True)
            if old.get("spec_digest") != manifest["spec_digest"]:
                raise SpecError(
                    f"{self.out} holds results of another spec (digest "
                    f"{str(old.get('spec_digest'))[:12]} vs {manifest['spec_digest'][:12]}, "
                    f"sweep {old.get('name')!r}); use another --out or remove the folder"
                )
            return True
        self.data.mkdir(parents=True, exist_ok=True)
        text = json.dumps(manifest, indent=2, default=str) + "\n"
        atomic_write(self.manifest_path, lambda fh: _write_bytes(fh, text.encode()))
        return False


def _write_bytes(fh: IO[bytes], data: bytes) -> None:
    fh.write(data)


def read_results(out: str | Path) -> pa.Table:
    """Every finished row of a sweep folder, ordered by run index (a pyarrow Table).

    out: the sweep's results folder. Raises :class:`WristdynError` when it holds no data.
    """
    store = ResultStore(out)
    files = sorted(p for p in store.data.glob("chunk-*.parquet") if _PART.match(p.name))
    if not files:
        raise WristdynError(f"{out}: no finished chunks under {store.data}")
    table = pa.concat_tables([pq.read_table(p) for p in files], promote_options="default")
    return table.sort_by("run_index").replace_schema_metadata(None)
