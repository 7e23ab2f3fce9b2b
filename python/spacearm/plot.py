"""Plots of capability ellipsoids and of capability-vs-parameter curves, on matplotlib.

>>> import matplotlib.pyplot as plt, numpy as np, spacearm
>>> from spacearm import plot
>>> robot = spacearm.Robot.builtin("jumping_leg")
>>> robot.gravity = [0, 0, 0]
>>> e = robot.ime(np.radians([45, 90]), "hip", 1.0, axes=["vx", "vz"])
>>> fig, ax = plt.subplots()
>>> artists = plot.ellipsoid(ax, e, label="IME")

An ellipsoid is drawn from its ``center``, ``radii`` and ``axes``. A set with more than two
(or three) task axes is drawn through ``dims``: ``mode="section"`` (default) is the slice with
every other component at zero (``Ellipsoid.section``), ``mode="projection"`` its shadow on those
coordinates. Empty sets draw nothing; unbounded ones raise ``ValueError``.

``polytope(ax, p)`` draws an exact ``spacearm.Polytope`` (docs/theory.md §7) the same way — its
2-D boundary, its 3-D faces, or a section / projection of a larger one — over the ellipsoid of
the same call by default.
"""

from __future__ import annotations

from typing import Any, Mapping, Optional, Sequence, Union

import numpy as np

__all__ = ["ellipsoid", "ellipsoids", "polytope", "polygon_section", "curves", "trajectory", "ellipse_points", "ellipsoid_surface"]


def _resolve_dims(e: Any, dims: Optional[Sequence[Union[int, str]]], want: int) -> list:
    names = list(e.task_axes)
    if dims is None:
        if e.dim != want:
            raise ValueError(f"dims: this set has {e.dim} task axes {names}; pick {want} of them, e.g. dims={names[:want]}")
        return names
    out = []
    for d in dims:
        if isinstance(d, str):
            if d not in names:
                raise ValueError(f"dims: {d!r} is not one of this set's task axes {names}")
            out.append(d)
        else:
            out.append(names[int(d)])
    if len(out) != want or len(set(out)) != want:
        raise ValueError(f"dims: expected {want} distinct task axes, got {list(dims)}")
    return out


def _reduced(e: Any, dims: list, mode: str):
    """(center, radii, axes) of the 2-D/3-D set to draw, in the order of ``dims``."""
    names = list(e.task_axes)
    if list(dims) == names:
        return np.asarray(e.center), np.asarray(e.radii), np.asarray(e.axes)
    idx = [names.index(d) for d in dims]
    if mode == "section":
        s = e.section(list(dims))
        order = [list(s.task_axes).index(d) for d in dims]
        return np.asarray(s.center)[order], np.asarray(s.radii), np.asarray(s.axes)[order, :]
    if mode == "projection":
        radii = np.asarray(e.radii)
        if not np.all(np.isfinite(radii)):
            raise ValueError("the set is unbounded; its projection is not an ellipse")
        axes = np.asarray(e.axes)
        cov = (axes * radii**2) @ axes.T  # the set is {c + C^(1/2) u : |u| <= 1}
        sub = cov[np.ix_(idx, idx)]
        lam, vec = np.linalg.eigh(sub)
        order = np.argsort(lam)[::-1]
        return np.asarray(e.center)[idx], np.sqrt(np.clip(lam[order], 0.0, None)), vec[:, order]
    raise ValueError(f"mode: {mode!r} is not one of 'section', 'projection'")


def ellipse_points(center: Any, radii: Any, axes: Any, n: int = 200) -> np.ndarray:
    """Boundary points (n, 2) of the 2-D ellipse ``{c + A diag(r) u : |u| = 1}``."""
    t = np.linspace(0.0, 2.0 * np.pi, n)
    u = np.stack([np.cos(t), np.sin(t)])
    return (np.asarray(center)[:, None] + np.asarray(axes) @ (np.asarray(radii)[:, None] * u)).T


def ellipsoid_surface(center: Any, radii: Any, axes: Any, n: int = 40):
    """Surface grids (x, y, z), each (n, n), of the 3-D ellipsoid, for ``plot_surface``."""
    u = np.linspace(0.0, 2.0 * np.pi, n)
    v = np.linspace(0.0, np.pi, n)
    sphere = np.stack([np.outer(np.cos(u), np.sin(v)), np.outer(np.sin(u), np.sin(v)), np.outer(np.ones_like(u), np.cos(v))])
    pts = np.einsum("ij,jkl->ikl", np.asarray(axes) * np.asarray(radii), sphere) + np.asarray(center)[:, None, None]
    return pts[0], pts[1], pts[2]


def ellipsoid(
    ax: Any,
    e: Any,
    dims: Optional[Sequence[Union[int, str]]] = None,
    mode: str = "section",
    scale: float = 1.0,
    center: bool = True,
    principal_axes: bool = False,
    label: Optional[str] = None,
    **kwargs: Any,
):
    """Draws the capability set ``e`` (a ``spacearm.Ellipsoid``) on ``ax``.

    A 2-D axes gets the boundary ellipse of two task components (``dims``, names or indices;
    default: the set's own two axes); a 3-D axes (``projection="3d"``) gets a surface of three.
    ``scale`` multiplies the coordinates (e.g. ``1e-3`` for kN); ``center`` marks the center,
    ``principal_axes`` draws the semi-axes; extra keyword arguments go to ``ax.plot`` (2-D) or
    ``ax.plot_surface`` (3-D). Axis labels are set from the task axes and units when empty.
    Returns the matplotlib artists drawn (an empty list for an empty set).
    """
    is3d = hasattr(ax, "plot_surface") and getattr(ax, "name", "") == "3d"
    want = 3 if is3d else 2
    dims = _resolve_dims(e, dims, want)
    if e.empty:
        return []
    c, r, a = _reduced(e, dims, mode)
    if not np.all(np.isfinite(r)):
        raise ValueError(f"the set is unbounded along {dims} (radii {r}); nothing finite to draw")
    c, r = c * scale, r * scale
    units = dict(zip(e.task_axes, e.units))
    artists = []
    if is3d:
        x, y, z = ellipsoid_surface(c, r, a)
        opts = {"alpha": 0.35, "linewidth": 0.0}
        opts.update(kwargs)
        if label is not None:
            opts["label"] = label
        artists.append(ax.plot_surface(x, y, z, **opts))
        if center:
            artists.append(ax.scatter([c[0]], [c[1]], [c[2]], marker="+", color="k"))
        for setter, getter, d in ((ax.set_xlabel, ax.get_xlabel, dims[0]), (ax.set_ylabel, ax.get_ylabel, dims[1]), (ax.set_zlabel, ax.get_zlabel, dims[2])):
            if not getter():
                setter(f"{d} [{units[d]}]")
        return artists
    pts = ellipse_points(c, r, a)
    (line,) = ax.plot(pts[:, 0], pts[:, 1], label=label, **kwargs)
    artists.append(line)
    color = line.get_color()
    if center:
        artists.append(ax.plot([c[0]], [c[1]], marker="+", color=color, linestyle="none")[0])
    if principal_axes:
        for k in range(2):
            tip = c + a[:, k] * r[k]
            artists.append(ax.plot([c[0], tip[0]], [c[1], tip[1]], color=color, linewidth=0.8, linestyle="--")[0])
    if not ax.get_xlabel():
        ax.set_xlabel(f"{dims[0]} [{units[dims[0]]}]")
    if not ax.get_ylabel():
        ax.set_ylabel(f"{dims[1]} [{units[dims[1]]}]")
    ax.set_aspect("equal", adjustable="datalim")
    return artists


def ellipsoids(ax: Any, sets: Mapping[str, Any], **kwargs: Any) -> dict:
    """Draws several sets ``{label: Ellipsoid}`` on one axes with a legend; returns the artists."""
    out = {label: ellipsoid(ax, e, label=label, **kwargs) for label, e in sets.items()}
    ax.legend()
    return out


def polygon_section(a: Any, b: Any, idx: Sequence[int]) -> np.ndarray:
    """The polygon ``{x : A x <= b}`` in the two coordinates ``idx`` with every other coordinate
    at zero, counter-clockwise (V, 2): every pair of its edge lines intersected, the points
    inside all half-spaces kept. Empty (0, 2) when the section is empty or degenerate."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    a2 = a[:, list(idx)]
    scale = max(1.0, float(np.max(np.abs(b)))) if b.size else 1.0
    pts = []
    for i in range(len(b)):
        for j in range(i + 1, len(b)):
            m = np.array([a2[i], a2[j]])
            if abs(np.linalg.det(m)) < 1e-12:
                continue
            x = np.linalg.solve(m, [b[i], b[j]])
            if np.all(a2 @ x <= b + 1e-9 * scale):
                pts.append(x)
    if len(pts) < 3:
        return np.zeros((0, 2))
    pts = np.unique(np.round(np.array(pts), 12), axis=0)
    c = pts.mean(axis=0)
    order = np.argsort(np.arctan2(pts[:, 1] - c[1], pts[:, 0] - c[0]))
    return pts[order]


def _hull_2d(pts: np.ndarray) -> np.ndarray:
    """Convex hull (counter-clockwise) of 2-D points, by Andrew's monotone chain."""
    pts = np.unique(pts, axis=0)
    if len(pts) < 3:
        return pts
    pts = pts[np.lexsort((pts[:, 1], pts[:, 0]))]

    def cross(o, p, q):
        return (p[0] - o[0]) * (q[1] - o[1]) - (p[1] - o[1]) * (q[0] - o[0])

    lower, upper = [], []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    for p in pts[::-1]:
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def polytope(
    ax: Any,
    p: Any,
    dims: Optional[Sequence[Union[int, str]]] = None,
    mode: str = "section",
    scale: float = 1.0,
    ellipsoid_too: bool = True,
    label: Optional[str] = None,
    **kwargs: Any,
):
    """Draws the exact capability polytope ``p`` (a ``spacearm.Polytope``) on ``ax``, over the
    ellipsoid of the same call (``p.ellipsoid``, dashed) unless ``ellipsoid_too=False``.

    A 2-D axes gets the boundary polygon of two task components (``dims``; default the set's own
    two): for a larger set ``mode="section"`` (default) slices it with every other component at
    zero (from its half-spaces, like ``Ellipsoid.section``), ``mode="projection"`` draws the hull
    of its vertices' shadow. A 3-D axes (``projection="3d"``) gets the faces of a 3-D polytope.
    ``scale`` multiplies the coordinates; extra keyword arguments go to ``ax.fill`` (2-D) or the
    ``Poly3DCollection`` (3-D). Returns the artists drawn (none for an empty set).
    """
    is3d = hasattr(ax, "plot_surface") and getattr(ax, "name", "") == "3d"
    want = 3 if is3d else 2
    dims = _resolve_dims(p, dims, want)
    artists: list = []
    if p.empty:
        return artists
    names = list(p.task_axes)
    idx = [names.index(d) for d in dims]
    units = dict(zip(p.task_axes, p.units))
    e = p.ellipsoid if ellipsoid_too else None
    if is3d:
        if p.dim != 3 or p.faces is None:
            raise ValueError(f"a 3-D plot needs a full 3-D polytope; this one has {p.dim} task axes {names} (ask axes=[...] of three)")
        from mpl_toolkits.mplot3d.art3d import Poly3DCollection

        v = np.asarray(p.vertices)[:, idx] * scale
        opts = {"alpha": 0.25, "edgecolor": "k", "linewidth": 0.4}
        opts.update(kwargs)
        coll = Poly3DCollection([v[list(f)] for f in np.asarray(p.faces)], label=label, **opts)
        ax.add_collection3d(coll)
        artists.append(coll)
        lo, hi = v.min(axis=0), v.max(axis=0)
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_zlim(lo[2], hi[2])
        if e is not None:
            artists += ellipsoid(ax, e, dims=dims, scale=scale, center=False, color="C1")
        for setter, getter, d in ((ax.set_xlabel, ax.get_xlabel, dims[0]), (ax.set_ylabel, ax.get_ylabel, dims[1]), (ax.set_zlabel, ax.get_zlabel, dims[2])):
            if not getter():
                setter(f"{d} [{units[d]}]")
        return artists
    if p.dim == 2 and list(dims) == names:
        poly = np.asarray(p.boundary if p.boundary is not None else p.vertices)
    elif mode == "section":
        a, b = p.halfspaces
        poly = polygon_section(a, b, idx)
    elif mode == "projection":
        poly = _hull_2d(np.asarray(p.vertices)[:, idx])
    else:
        raise ValueError(f"mode: {mode!r} is not one of 'section', 'projection'")
    if len(poly) < 3:
        return artists
    poly = poly * scale
    opts = {"alpha": 0.25}
    opts.update(kwargs)
    artists += ax.fill(poly[:, 0], poly[:, 1], label=label, **opts)
    closed = np.vstack([poly, poly[:1]])
    artists += ax.plot(closed[:, 0], closed[:, 1], color=artists[0].get_facecolor(), linewidth=1.0, alpha=1.0)
    if e is not None and not e.empty:
        artists += ellipsoid(ax, e, dims=dims, mode=mode, scale=scale, center=False, linestyle="--", color="k", linewidth=0.8)
    if not ax.get_xlabel():
        ax.set_xlabel(f"{dims[0]} [{units[dims[0]]}]")
    if not ax.get_ylabel():
        ax.set_ylabel(f"{dims[1]} [{units[dims[1]]}]")
    ax.set_aspect("equal", adjustable="datalim")
    return artists


def curves(
    ax: Any,
    x: Any,
    ys: Mapping[str, Any],
    xlabel: Optional[str] = None,
    ylabel: Optional[str] = None,
    mark_peak: bool = False,
    **kwargs: Any,
) -> dict:
    """Capability-vs-parameter curves: one line per ``{label: y}`` over the shared ``x``
    (e.g. the IME length along +z against a joint angle, or the torque-to-force efficiency
    against the payload mass). ``mark_peak`` marks and annotates each curve's maximum (NaN
    entries are skipped). Returns ``{label: line}``."""
    x = np.asarray(x, dtype=float)
    lines = {}
    for label, y in ys.items():
        y = np.asarray(y, dtype=float)
        if y.shape != x.shape:
            raise ValueError(f"ys[{label!r}]: expected shape {x.shape} like x, got {y.shape}")
        (line,) = ax.plot(x, y, label=label, **kwargs)
        lines[label] = line
        if mark_peak and np.any(np.isfinite(y)):
            i = int(np.nanargmax(y))
            ax.plot([x[i]], [y[i]], marker="o", color=line.get_color())
            ax.annotate(f"{x[i]:.3g}", (x[i], y[i]), textcoords="offset points", xytext=(4, 4), fontsize=8)
    if xlabel:
        ax.set_xlabel(xlabel)
    if ylabel:
        ax.set_ylabel(ylabel)
    if len(ys) > 1:
        ax.legend()
    ax.grid(True, alpha=0.3)
    return lines


_EVENT_COLORS = {
    "capture": "tab:red",
    "release": "tab:green",
    "touchdown": "tab:brown",
    "liftoff": "tab:purple",
    "slip": "tab:orange",
    "stick": "tab:olive",
    "lock": "tab:gray",
    "unlock": "tab:cyan",
}


def trajectory(traj: Any, axes: Optional[Sequence[Any]] = None, events: bool = True) -> list:
    """A ``Robot.simulate`` trajectory against time: the base position (m), the joint angles
    (rad), and, when it has contacts, their normal forces (N) — one panel each, with a dashed
    vertical line at every event (coloured by kind, labelled once). ``axes``: the matplotlib
    axes to draw into (as many as panels; default a new figure). Returns the axes."""
    import matplotlib.pyplot as plt

    t = np.asarray(traj.time)
    forces = np.asarray(traj.contact_forces)
    nc = forces.shape[1] if forces.ndim == 3 else 0
    panels = 3 if nc else 2
    if axes is None:
        fig, axes = plt.subplots(panels, 1, sharex=True, figsize=(8, 2.6 * panels))
    axes = list(np.atleast_1d(axes))
    if len(axes) < panels:
        raise ValueError(f"axes: {panels} panels to draw, got {len(axes)} axes")
    p = np.asarray(traj.base_position)
    for k, name in enumerate("xyz"):
        axes[0].plot(t, p[:, k], label=f"base {name}")
    axes[0].set_ylabel("base position [m]")
    q = np.asarray(traj.q)
    for j in range(q.shape[1]):
        axes[1].plot(t, q[:, j], label=f"q{j}")
    axes[1].set_ylabel("joint angles [rad]")
    if nc:
        modes = np.asarray(traj.contact_modes)
        for c in range(nc):
            # The normal force: the component against gravity's plane is not known here, so
            # the force's norm projected on its own direction at contact; off samples are 0.
            fn = np.where(modes[:, c] > 0, np.linalg.norm(forces[:, c, :], axis=1), 0.0)
            axes[2].plot(t, fn, label=f"|f| contact {c}")
        axes[2].set_ylabel("contact force [N]")
    if events:
        seen = set()
        for e in traj.events:
            kind = e["kind"]
            for ax in axes[:panels]:
                ax.axvline(e["time"], color=_EVENT_COLORS.get(kind, "k"), linestyle="--", linewidth=0.8, label=None if kind in seen or ax is not axes[0] else kind)
            seen.add(kind)
    for ax in axes[:panels]:
        ax.grid(True, alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7, loc="best")
    axes[panels - 1].set_xlabel("t [s]")
    return axes[:panels]
