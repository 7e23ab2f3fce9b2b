"""spacearm.plot draws what the ellipsoid is: boundary points satisfy its equation."""

from __future__ import annotations

import numpy as np
import pytest

import spacearm

mpl = pytest.importorskip("matplotlib")
mpl.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from spacearm import plot  # noqa: E402


def on_boundary(e, pts):
    """(x − c)ᵀ AᵀA (x − c) / (1 − r²) for each point: 1 on the boundary."""
    d = pts - e.center
    return np.einsum("ij,jk,ik->i", d, e.shape(), d) / (1.0 - e.residual_sq)


@pytest.fixture
def leg():
    r = spacearm.Robot.builtin("jumping_leg")
    r.gravity = [0, 0, -9.81]
    return r


def test_2d_ellipse_is_the_boundary(leg, tmp_path):
    e = leg.ime(np.radians([45, 90]), "hip", 1.0, axes=["vx", "vz"])
    assert np.any(e.center != 0)  # gravity moves the center
    fig, ax = plt.subplots()
    artists = plot.ellipsoid(ax, e, label="IME", principal_axes=True)
    line = artists[0]
    pts = np.column_stack(line.get_data())
    np.testing.assert_allclose(on_boundary(e, pts), 1.0, rtol=1e-9)
    assert ax.get_xlabel() == "vx [N]" and ax.get_ylabel() == "vz [N]"
    plot.ellipsoids(ax, {"DME": leg.dme(np.radians([45, 90]), "hip", axes=["vx", "vz"]), "MFE": leg.mfe(np.radians([45, 90]), "hip", axes=["vx", "vz"])})
    fig.savefig(tmp_path / "leg.png")
    plt.close(fig)
    assert (tmp_path / "leg.png").stat().st_size > 1000


def test_sections_and_projections_of_a_6d_set(tmp_path):
    r = spacearm.Robot.builtin("sat7")
    e = r.ime([0.3, -0.8, 0.2, 1.1, -0.4, 0.6, 0.1], "hand", spacearm.Payload(100.0, inertia=[10, 10, 10]))
    fig, ax = plt.subplots()
    sec = plot.ellipsoid(ax, e, dims=["vx", "vz"], mode="section")[0]
    pts = np.column_stack(sec.get_data())
    s = e.section(["vx", "vz"])
    np.testing.assert_allclose(on_boundary(s, pts), 1.0, rtol=1e-9)
    proj = plot.ellipsoid(ax, e, dims=[0, 2], mode="projection")[0]
    ppts = np.column_stack(proj.get_data())
    # The projection contains the section and touches the set's extent along x.
    assert np.max(ppts[:, 0]) >= np.max(pts[:, 0]) - 1e-9
    cov = e.axes @ np.diag(e.radii**2) @ e.axes.T
    assert np.max(ppts[:, 0]) == pytest.approx(np.sqrt(cov[0, 0]), rel=1e-3)
    with pytest.raises(ValueError, match="dims"):
        plot.ellipsoid(ax, e)
    with pytest.raises(ValueError, match="dims"):
        plot.ellipsoid(ax, e, dims=["vx", "vq"])
    with pytest.raises(ValueError, match="mode"):
        plot.ellipsoid(ax, e, dims=["vx", "vy"], mode="shadow")
    plt.close(fig)


def test_3d_surface(tmp_path):
    r = spacearm.Robot.builtin("sat7")
    e = r.ime([0.3, -0.8, 0.2, 1.1, -0.4, 0.6, 0.1], "hand", 100.0, axes=["vx", "vy", "vz"])
    x, y, z = plot.ellipsoid_surface(e.center, e.radii, e.axes)
    pts = np.column_stack([x.ravel(), y.ravel(), z.ravel()])
    np.testing.assert_allclose(on_boundary(e, pts), 1.0, rtol=1e-9)
    fig = plt.figure()
    ax = fig.add_subplot(projection="3d")
    artists = plot.ellipsoid(ax, e, color="tab:blue")
    assert artists and ax.get_zlabel() == "vz [N]"
    fig.savefig(tmp_path / "ime3d.png")
    plt.close(fig)


def test_curves_and_empty_sets(tmp_path):
    fig, ax = plt.subplots()
    x = np.linspace(0, 1, 11)
    lines = plot.curves(ax, x, {"a": x * (1 - x), "b": np.where(x > 0.5, np.nan, x)}, xlabel="x", ylabel="y", mark_peak=True)
    assert set(lines) == {"a", "b"} and ax.get_xlabel() == "x"
    with pytest.raises(ValueError, match="shape"):
        plot.curves(ax, x, {"c": x[:3]})
    empty = spacearm.Robot.builtin("arm_7dof").ime([0.1, 0.5, 0.2, 0.8, 0.1, 0.3, 0.2], "hand", 1.0, torque_limits=100.0, axes=["vx", "vz"])
    assert empty.empty and plot.ellipsoid(ax, empty) == []
    plt.close(fig)
