"""A release capability map of sat7 on Dask (examples/scenarios/sat7_release_map.toml).

    python python/examples/release_map.py [--out DIR] [--workers N] [--overwrite]

Where in front of the base can the hand, pointing +x, push a 10–1000 kg payload at 0.1 m/s²
within the joint limits, and at what least Σ|τ|? The scenario's 144 points (4 masses × 4 × 3 × 3
hand positions) run as ``spacearm.maps.run`` tasks on a local cluster of ``--workers`` processes
(default 2), streamed into DIR/release_map.zarr (resumed if interrupted and run again), then
drawn with ``spacearm.map_plot.write_figures`` (the figures of ``spacearm plot``) under DIR
(default out/). Prints the store, the figures and the run's statistics. Same as

    spacearm map examples/scenarios/sat7_release_map.toml --out out/release_map.zarr --workers 2
    spacearm plot out/release_map.zarr --out out

Needs ``pip install "dask[distributed]" xarray zarr matplotlib``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
SCENARIO = REPO / "examples" / "scenarios" / "sat7_release_map.toml"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=Path("out"), help="folder for release_map.zarr and the PNGs (default out/)")
    ap.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    ap.add_argument("--scenario", type=Path, default=SCENARIO, help="scenario file (default the shipped sat7 release map)")
    ap.add_argument("--overwrite", action="store_true", help="recompute from scratch instead of resuming")
    args = ap.parse_args()

    from spacearm import map_plot, maps

    store = args.out / "release_map.zarr"
    ds = maps.run(args.scenario, out=store, workers=args.workers, overwrite=args.overwrite)
    print(store)
    for f in map_plot.write_figures(ds, args.out):
        print(f)
    a = ds.attrs
    ok = int((ds.status == 0).sum())
    print(f"{a['n_points']} points ({ok} optimal), {a['tasks_submitted']} tasks of {a['chunk_size']} points this run, "
          f"{a['points_computed']} points in {a['wall_s']:.1f} s on {a['threads']} workers")


if __name__ == "__main__":
    main()
