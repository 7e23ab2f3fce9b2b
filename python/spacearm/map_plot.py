"""PNG figures of a capability map (``spacearm.maps``), on matplotlib's Agg backend.

``write_figures(ds, out_dir)`` draws, for a grid map (dims mass, x, y, z, orientation):

- per payload mass, x–y heatmaps of the torque measure (the first of ``sum_abs_tau``,
  ``cost``, ``max_torque_ratio``, ``ime_length``, ``effective_mass`` the map has) at each z
  slice (the middle one when there are more than ``MAX_Z_PANELS``), at one hand orientation;
  points whose value is NaN (the status says the point failed) are masked and marked by status
  (× infeasible, ○ failed, · not computed); colour bars carry the variable's units;
- the same for ``ime_length`` when the map has it;
- ``cost`` (else the measure) against payload mass at the centre point of the grid.

For a posture-sample map (dims mass, sample): the measure and ``ime_length`` against the sample
index, one line per mass, and ``cost`` (else the measure) against mass at the middle sample.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, List

import numpy as np

__all__ = ["write_figures", "measure_name", "grid_heatmaps", "cost_vs_mass", "sample_lines"]

MAX_Z_PANELS = 6
# Markers of the points without a value, by status name (others: a square).
MARKERS = {"infeasible": "x", "failed": "o", "not computed": "."}


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


MEASURES = ("sum_abs_tau", "cost", "max_torque_ratio", "ime_length", "effective_mass")


def measure_name(ds: Any) -> str:
    """The variable the heatmaps show: the first of MEASURES the map has."""
    for name in MEASURES:
        if name in ds.data_vars:
            return name
    raise ValueError(f"the map has none of {list(MEASURES)} (variables: {sorted(ds.data_vars)})")


def _label(ds: Any, name: str) -> str:
    units = ds[name].attrs.get("units", "")
    return f"{name} [{units}]" if units else name


def _legend(ds: Any) -> dict:
    """{status code: name}, with -1 (or the unsigned maximum) "not computed"."""
    import json

    legend = ds.attrs.get("status_legend", {})
    if isinstance(legend, str):
        legend = json.loads(legend)
    out = {int(k): v for k, v in legend.items()}
    if "not_computed" in ds.status.attrs:
        out[int(ds.status.attrs["not_computed"])] = "not computed"
    return out


def _edges(v: np.ndarray) -> np.ndarray:
    """Cell edges around the grid values (a single value gets a cell 0.1 wide)."""
    v = np.asarray(v, float)
    if v.size == 1:
        return np.array([v[0] - 0.05, v[0] + 0.05])
    mid = 0.5 * (v[1:] + v[:-1])
    return np.concatenate([[2 * v[0] - mid[0]], mid, [2 * v[-1] - mid[-1]]])


def grid_heatmaps(ds: Any, name: str, mass_index: int, out: Path, orientation_index: int = 0) -> Path:
    """One PNG: ``name`` over x (horizontal) and y at each z (or the middle z) for one mass."""
    plt = _plt()
    zs = ds.z.values
    z_idx = list(range(len(zs))) if len(zs) <= MAX_Z_PANELS else [len(zs) // 2]
    sel = ds[name].isel(mass=mass_index, orientation=orientation_index)
    vals = np.asarray(sel.values, float)  # (x, y, z)
    status = np.asarray(ds.status.isel(mass=mass_index, orientation=orientation_index).values)
    legend = _legend(ds)
    finite = vals[np.isfinite(vals)]
    vmin, vmax = (finite.min(), finite.max()) if finite.size else (0.0, 1.0)
    fig, axes = plt.subplots(1, len(z_idx), figsize=(4.2 * len(z_idx) + 1.2, 3.8), squeeze=False, constrained_layout=True)
    xe, ye = _edges(ds.x.values), _edges(ds.y.values)
    mesh = None
    for ax, k in zip(axes[0], z_idx):
        v = vals[:, :, k].T  # rows y, columns x
        mesh = ax.pcolormesh(xe, ye, np.ma.masked_invalid(v), vmin=vmin, vmax=vmax, cmap="viridis", shading="flat")
        bad = ~np.isfinite(v)
        if bad.any():
            gx, gy = np.meshgrid(ds.x.values, ds.y.values)
            st = status[:, :, k].T
            for code in np.unique(st[bad]):
                sel_ = bad & (st == code)
                status_name = legend.get(int(code), f"status {code}")
                ax.plot(gx[sel_], gy[sel_], MARKERS.get(status_name, "s"), color="0.4", ms=6, mfc="none", label=status_name)
            ax.legend(loc="upper right", fontsize="small")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_title(f"z = {zs[k]:g} m", fontsize="medium")
        ax.set_aspect("equal")
    fig.colorbar(mesh, ax=axes[0].tolist(), label=_label(ds, name))
    m = float(ds.mass.values[mass_index])
    q = ds.orientation_xyzw.values[orientation_index]
    fig.suptitle(f"{name}, payload {m:g} kg, hand orientation xyzw {np.round(q, 3).tolist()}", fontsize="medium")
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def _centre(ds: Any, skip=("mass",)) -> dict:
    return {d: ds.sizes[d] // 2 for d in ds.status.dims if d not in skip}


def cost_vs_mass(ds: Any, out: Path, name: str) -> Path:
    """One PNG: ``name`` against payload mass at the centre point of the other dims; failed
    masses marked at the bottom of the axes."""
    plt = _plt()
    at = _centre(ds)
    v = np.asarray(ds[name].isel(**at).values, float)
    m = ds.mass.values
    fig, ax = plt.subplots(figsize=(5.5, 3.8), constrained_layout=True)
    ok = np.isfinite(v)
    ax.plot(m[ok], v[ok], "o-", label=name)
    if (~ok).any():
        ax.plot(m[~ok], np.zeros((~ok).sum()), "x", color="0.5", transform=ax.get_xaxis_transform(), clip_on=False, label="failed")
    ax.set_xlabel("payload mass [kg]")
    ax.set_ylabel(_label(ds, name))
    if m.size > 1 and m.min() > 0 and m.max() / m.min() > 20:
        ax.set_xscale("log")
    where = ", ".join(f"{d} = {_coord_text(ds, d, i)}" for d, i in at.items())
    ax.set_title(f"{name} at {where}", fontsize="small")
    ax.legend(fontsize="small")
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def _coord_text(ds: Any, dim: str, i: int) -> str:
    if dim in ("x", "y", "z"):
        return f"{float(ds[dim].values[i]):g} m"
    return f"#{i}"


def sample_lines(ds: Any, name: str, out: Path) -> Path:
    """One PNG: ``name`` against the posture sample index, one line per mass; NaN = failed."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.5, 3.8), constrained_layout=True)
    for i, m in enumerate(ds.mass.values):
        v = np.asarray(ds[name].isel(mass=i).values, float)
        ax.plot(np.arange(v.size), v, ".-", label=f"{m:g} kg")
    ax.set_xlabel("posture sample")
    ax.set_ylabel(_label(ds, name))
    ax.legend(fontsize="small", title="payload")
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def write_figures(ds: Any, out_dir: Path, orientation_index: int = 0) -> List[Path]:
    """Every figure of the map ``ds`` (the N-D view, ``spacearm.maps.open_map``) as PNGs under
    ``out_dir`` (created); returns their paths."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    measure = measure_name(ds)
    names = [measure] + (["ime_length"] if "ime_length" in ds.data_vars and measure != "ime_length" else [])
    files: List[Path] = []
    if "sample" in ds.status.dims:
        for name in names:
            files.append(sample_lines(ds, name, out_dir / f"{name}_vs_sample.png"))
    else:
        if not 0 <= orientation_index < ds.sizes["orientation"]:
            raise ValueError(f"orientation index {orientation_index} out of range 0..{ds.sizes['orientation'] - 1}")
        for name in names:
            for i, m in enumerate(ds.mass.values):
                files.append(grid_heatmaps(ds, name, i, out_dir / f"{name}_mass{i}_{m:g}kg.png", orientation_index))
    cost = "cost" if "cost" in ds.data_vars else measure
    files.append(cost_vs_mass(ds, out_dir / f"{cost}_vs_mass.png", cost))
    return files

