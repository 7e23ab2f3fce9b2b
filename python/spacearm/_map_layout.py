"""The Dataset layout of a capability map (docs/python.md, "Maps on Dask").

Stored ("flat") layout, the same in a zarr store and in memory:

- each output of ``Scenario.outputs`` is a variable on ``("point", *trailing)``: ``point`` is the
  flat point index (C order over ``Scenario.dims``), trailing dims are ``joint`` (``nq``, named by
  ``robot.joint_names``), ``axis6`` (6, ``vx vy vz wx wy wz``) or ``<name>_dim<k>``;
- ``done`` on ``chunk``: True once every point of chunk ``c`` (points ``c·chunk_size`` to
  ``min((c+1)·chunk_size, n_points)``) is written;
- the scenario coordinates: ``mass`` (kg); a grid's ``x``, ``y``, ``z`` (m) and
  ``orientation`` (index) with ``orientation_xyzw`` (quaternion, world ← hand); a posture
  list's ``sample`` (index) with ``sample_q`` (rad);
- attrs: the normalized scenario TOML, its kind, frame, dims, chunk size, status legend.

``nd_view`` turns it into the N-D view (``point`` unravelled to the scenario dims), lazily for
dask-backed variables.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np

AXES6 = ("vx", "vy", "vz", "wx", "wy", "wz")
# Units of per-joint quantities: a 6-vector with these units is on `joint` when nq == 6.
_JOINT_UNITS = {"rad", "rad/s", "rad/s²", "N·m", "N·m or N", "rad or m", "1"}
RESERVED = {"point", "chunk", "done", "joint", "axis6", "xyzw", "mass", "x", "y", "z", "orientation",
            "orientation_xyzw", "sample", "sample_q"}
FORMAT = "spacearm-map-1"


def status_fill(dtype: np.dtype) -> int:
    """The value of a status not computed yet: -1 (the largest value for an unsigned type)."""
    dtype = np.dtype(dtype)
    return -1 if dtype.kind == "i" else int(np.iinfo(dtype).max)


def float_fill(dtype: np.dtype):
    return np.nan if np.dtype(dtype).kind in "fc" else 0


def trailing_dims(name: str, shape: tuple, units: str, nq: int) -> tuple:
    dims = []
    for k, n in enumerate(shape):
        if n == nq and (n != 6 or units in _JOINT_UNITS):
            dims.append("joint")
        elif n == 6:
            dims.append("axis6")
        else:
            dims.append(f"{name}_dim{k}")
    return tuple(dims)


class Layout:
    """Names, dims, shapes and dtypes of a map of scenario ``sc``; ``dtypes`` (name → dtype)
    from a probe evaluation, ``chunk_size`` points per task and per zarr chunk."""

    def __init__(self, sc: Any, dtypes: dict, chunk_size: int):
        self.dims = {str(k): int(v) for k, v in sc.dims.items()}
        self.n_points = int(sc.n_points)
        if int(np.prod(list(self.dims.values()))) != self.n_points:
            raise ValueError(f"scenario: n_points {self.n_points} is not the product of dims {self.dims}")
        self.chunk_size = int(chunk_size)
        self.n_chunks = -(-self.n_points // self.chunk_size)
        self.joint_names = list(sc.robot.joint_names)
        nq = len(self.joint_names)
        self.vars = {}  # name -> (dims, trailing shape, dtype, units, description)
        for name, shape, units, desc in sc.outputs:
            shape = tuple(int(s) for s in shape)
            if name in RESERVED or name in self.dims:
                raise ValueError(f"scenario output {name!r} clashes with a dimension or coordinate name of the map layout")
            if name not in dtypes:
                raise ValueError(f"scenario output {name!r} is listed in Scenario.outputs but evaluate() did not return it")
            self.vars[name] = (("point",) + trailing_dims(name, shape, units, nq), shape, np.dtype(dtypes[name]), units, desc)
        if "status" not in self.vars:
            raise ValueError("scenario outputs have no 'status'")
        if np.dtype(self.vars["status"][2]).kind not in "iu":
            raise ValueError(f"scenario output 'status' is {self.vars['status'][2]}, expected an integer type")
        self.kind = sc.kind
        self.frame = sc.frame
        self.toml = sc.to_toml()
        self.path = sc.path
        self.legend = {int(k): str(v) for k, v in sc.status_legend.items()}
        self.coords = {k: np.asarray(v) for k, v in sc.coords.items()}

    def chunk_range(self, c: int) -> tuple:
        start = c * self.chunk_size
        return start, min(start + self.chunk_size, self.n_points)

    def fill(self, name: str):
        dtype = self.vars[name][2]
        return status_fill(dtype) if name == "status" else float_fill(dtype)

    def check_result(self, res: dict, start: int, stop: int) -> None:
        """A chunk's evaluate() result has every output, the contract's shapes and the dtypes the
        map was created with (so a chunk is never written half or converted)."""
        missing = set(self.vars) - set(res)
        if missing:
            raise ValueError(f"Scenario.evaluate({start}, {stop}) returned no {sorted(missing)}")
        for name, (_, shape, dtype, _, _) in self.vars.items():
            a = res[name]
            if a.shape != (stop - start,) + shape or a.dtype != dtype:
                raise ValueError(f"Scenario.evaluate({start}, {stop})[{name!r}] is {a.dtype}{a.shape}, expected {dtype}{(stop - start,) + shape}")

    # --- the xarray objects ----------------------------------------------------------------

    def coord_vars(self) -> dict:
        """xarray coordinate specs: {name: (dims, values, attrs)}."""
        c = self.coords
        out = {"mass": (("mass",), c["mass"].astype(float), {"units": "kg", "long_name": "payload mass"})}
        if "sample" in self.dims:
            out["sample"] = (("sample",), np.arange(self.dims["sample"]), {"long_name": "posture sample index"})
            out["sample_q"] = (("sample", "joint"), np.asarray(c["sample"], float), {"units": "rad", "long_name": "sampled joint angles"})
        else:
            for k in ("x", "y", "z"):
                out[k] = ((k,), c[k].astype(float), {"units": "m", "long_name": f"hand position {k}, world ({self.frame} frame origin)"})
            out["orientation"] = (("orientation",), np.arange(self.dims["orientation"]), {"long_name": "hand orientation index"})
            out["orientation_xyzw"] = (("orientation", "xyzw"), np.asarray(c["orientation"], float),
                                       {"units": "1", "long_name": "hand orientation quaternion [x, y, z, w], world <- hand"})
            out["xyzw"] = (("xyzw",), np.array(["x", "y", "z", "w"], dtype=object), {})
        out["joint"] = (("joint",), np.array(self.joint_names, dtype=object), {"long_name": "joint, in the order of q"})
        if any("axis6" in v[0] for v in self.vars.values()):
            out["axis6"] = (("axis6",), np.array(AXES6, dtype=object), {"long_name": "twist/wrench component, linear first"})
        return out

    def var_attrs(self, name: str) -> dict:
        _, _, _, units, desc = self.vars[name]
        attrs = {"units": units, "description": desc}
        if name == "status":
            attrs["flag_values"] = sorted(self.legend)
            attrs["flag_meanings"] = " ".join(self.legend[k].replace(" ", "_") for k in sorted(self.legend))
            attrs["not_computed"] = self.fill("status")
        return attrs

    def attrs(self) -> dict:
        return {
            "format": FORMAT,
            "scenario_toml": self.toml,
            "scenario_path": self.path or "",
            "kind": self.kind,
            "frame": self.frame,
            "dims": json.dumps(self.dims),
            "n_points": self.n_points,
            "chunk_size": self.chunk_size,
            "n_chunks": self.n_chunks,
            "status_legend": json.dumps({str(k): v for k, v in sorted(self.legend.items())}),
            "layout": "flat: variables on (point, ...), point = C-order index over dims; spacearm.maps.open_map gives the N-D view",
        }

    def empty_arrays(self, lazy: bool) -> dict:
        """{name: array filled with the not-computed value}: dask arrays chunked like the
        store (lazy=True, nothing computed) or numpy arrays."""
        out = {}
        for name, (_, shape, dtype, _, _) in self.vars.items():
            full_shape = (self.n_points,) + shape
            if lazy:
                import dask.array as da

                out[name] = da.full(full_shape, self.fill(name), dtype=dtype, chunks=(self.chunk_size,) + shape)
            else:
                out[name] = np.full(full_shape, self.fill(name), dtype=dtype)
        return out

    def dataset(self, arrays: dict, done) -> Any:
        import xarray as xr

        data = {name: (self.vars[name][0], arrays[name], self.var_attrs(name)) for name in self.vars}
        data["done"] = (("chunk",), done, {"description": f"chunk c holds points c*{self.chunk_size} .. (c+1)*{self.chunk_size}-1, all written"})
        return xr.Dataset(data, coords=self.coord_vars(), attrs=self.attrs())


def nd_view(flat: Any) -> Any:
    """The N-D view of a flat map Dataset: each ``(point, ...)`` variable reshaped to
    ``(*dims, ...)`` (a reshape, lazy on dask arrays), attrs kept, ``status_legend`` as a dict
    {int: str}."""
    import xarray as xr

    if flat.attrs.get("format") != FORMAT:
        raise ValueError(f"not a spacearm map (attrs['format'] is {flat.attrs.get('format')!r}, expected {FORMAT!r})")
    dims = json.loads(flat.attrs["dims"])
    names, sizes = list(dims), tuple(dims.values())
    data = {}
    for name, v in flat.data_vars.items():
        if v.dims and v.dims[0] == "point":
            data[name] = (tuple(names) + v.dims[1:], v.data.reshape(sizes + v.shape[1:]), v.attrs)
        else:
            data[name] = v
    attrs = dict(flat.attrs)
    attrs["status_legend"] = {int(k): s for k, s in json.loads(flat.attrs["status_legend"]).items()}
    attrs["dims"] = dims
    return xr.Dataset(data, coords={k: c for k, c in flat.coords.items() if "point" not in c.dims}, attrs=attrs)
