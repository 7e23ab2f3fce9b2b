"""Where a map's chunks go: a zarr store on disk (``ZarrSink``) or numpy arrays (``MemorySink``).

One writer (the client). A chunk's data is written first, then its ``done`` flag: zarr writes
each chunk file whole (a temporary file renamed into place), and every task chunk is exactly
one zarr chunk along ``point``, so a crash leaves at worst a chunk rewritten on resume, never a
half-written chunk marked done.
"""

from __future__ import annotations

import shutil
import warnings
from pathlib import Path

import numpy as np

from ._map_layout import FORMAT, Layout

# Flags per zarr chunk of `done`: one small read-modify-write per finished task.
DONE_CHUNK = 4096


class MemorySink:
    def __init__(self, layout: Layout):
        self.layout = layout
        self.arrays = layout.empty_arrays(lazy=False)
        self.done = np.zeros(layout.n_chunks, bool)

    def write(self, c: int, start: int, stop: int, res: dict) -> None:
        for name, a in self.arrays.items():
            a[start:stop] = res[name]
        self.done[c] = True

    def dataset(self):
        return self.layout.dataset(self.arrays, self.done)


def is_map_store(path: Path) -> bool:
    return (path / "zarr.json").is_file() or (path / ".zgroup").is_file()


def read_attrs(path: Path) -> dict:
    import zarr

    return dict(zarr.open_group(str(path), mode="r").attrs)


class ZarrSink:
    """A map store at ``path``: ``create`` a new one (overwriting only a map store), or
    ``open`` an existing one to resume."""

    def __init__(self, path: Path, layout: Layout):
        import zarr

        self.path = path
        self.layout = layout
        self.group = zarr.open_group(str(path), mode="r+")
        self.arrays = {name: self.group[name] for name in layout.vars}
        self.done_array = self.group["done"]
        self.done = np.asarray(self.done_array[:], bool)

    @classmethod
    def create(cls, path: Path, layout: Layout, overwrite: bool) -> "ZarrSink":
        if path.exists():
            if not overwrite:
                raise FileExistsError(f"{path} exists (pass overwrite=True / --overwrite to replace it)")
            if not is_map_store(path):
                raise FileExistsError(f"{path} exists and is not a zarr store; refusing to overwrite it")
            shutil.rmtree(path)
        ds = layout.dataset(layout.empty_arrays(lazy=True), np.zeros(layout.n_chunks, bool))
        enc = {}
        for name, (_, shape, _, _, _) in layout.vars.items():
            enc[name] = {"chunks": (layout.chunk_size,) + shape, "fill_value": layout.fill(name)}
        enc["done"] = {"chunks": (min(layout.n_chunks, DONE_CHUNK),)}
        with warnings.catch_warnings():
            # zarr 3: consolidated metadata is not in the v3 spec yet, xarray still reads it.
            warnings.filterwarnings("ignore", message=".*[Cc]onsolidated metadata.*")
            warnings.filterwarnings("ignore", message=".*not part of the Zarr format 3.*")
            ds.to_zarr(str(path), mode="w", compute=False, encoding=enc, consolidated=True)
        return cls(path, layout)

    @classmethod
    def open(cls, path: Path, layout: Layout) -> "ZarrSink":
        attrs = read_attrs(path)
        if attrs.get("format") != FORMAT:
            raise ValueError(f"{path} is not a spacearm map store (attrs['format'] = {attrs.get('format')!r})")
        return cls(path, layout)

    def write(self, c: int, start: int, stop: int, res: dict) -> None:
        for name, arr in self.arrays.items():
            arr[start:stop] = res[name]
        self.done_array[c] = True  # after the data: a chunk is done only once it is whole
        self.done[c] = True

