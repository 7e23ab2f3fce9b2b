"""The ``spacearm`` command: mission studies from a scenario file (docs/python.md, "Maps on Dask").

    spacearm map SCENARIO --out MAP.zarr [--workers N | --scheduler ADDRESS] [--chunk-size K] [--overwrite] [--no-progress]
    spacearm release SCENARIO [--point I]      # single-point study, JSON on stdout
    spacearm capture SCENARIO [--point I]
    spacearm plot MAP.zarr --out DIR [--orientation I]

Exit codes: 0 success; 2 a bad scenario file, bad argument or refused store (a one-line message
on stderr, ``file:line: key: ...`` for a scenario file, no traceback); 130 interrupted (Ctrl-C;
``spacearm map`` resumes from the finished chunks when run again).
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from pathlib import Path
from typing import Any, List, Optional

import numpy as np

EXIT_USAGE = 2
EXIT_INTERRUPTED = 130


class CliError(Exception):
    """A user error reported as one line on stderr with exit code 2."""


def _load(path: str) -> Any:
    from .maps import load_scenario

    return load_scenario(path)


# --- map -----------------------------------------------------------------------------------


def cmd_map(args: argparse.Namespace) -> int:
    from . import maps

    sc = _load(args.scenario)
    client = None
    if args.scheduler:
        from distributed import Client

        client = Client(args.scheduler)
    try:
        ds = maps.run(sc, client=client, out=args.out, chunk_size=args.chunk_size, progress=not args.no_progress,
                      workers=args.workers, overwrite=args.overwrite)
    except KeyboardInterrupt:
        print(f"spacearm map: interrupted; the finished chunks are in {args.out}, run the same command again to resume",
              file=sys.stderr)
        return EXIT_INTERRUPTED
    finally:
        if client is not None:
            client.close()
    a = ds.attrs
    rate = a["points_per_s"]
    print(f"{args.out}: {a['n_points']} points {json.dumps(a['dims'])}, {a['n_chunks']} chunks of {a['chunk_size']}; "
          f"this run: {a['tasks_submitted']} tasks, {a['points_computed']} points in {a['wall_s']:.1f} s"
          + (f" ({rate:.3g} points/s on {a['threads']} workers)" if rate else ""))
    return 0


# --- release / capture ---------------------------------------------------------------------


def _finite_or_text(x: float) -> Any:
    if math.isnan(x):
        return None
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return x


def jsonable(v: Any) -> Any:
    """numpy → JSON: arrays as nested lists, NaN as null (a failed point), ±inf as "inf"/"-inf"."""
    if isinstance(v, np.ndarray):
        return jsonable(v.tolist())
    if isinstance(v, dict):
        return {str(k): jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [jsonable(x) for x in v]
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        return _finite_or_text(float(v))
    return v


def point_of(sc: Any, point: Optional[int]) -> tuple:
    """(index I within one mass, {dim: coordinate} of that point, [flat index per mass]).
    ``point`` None: the centre point (each non-mass dim at size // 2)."""
    dims = dict(sc.dims)
    names = list(dims)
    if not names or names[0] != "mass":
        raise CliError(f"scenario dims {names}: expected 'mass' first")
    rest = tuple(dims[d] for d in names[1:])
    per_mass = int(np.prod(rest)) if rest else 1
    if point is None:
        point = int(np.ravel_multi_index(tuple(s // 2 for s in rest), rest)) if rest else 0
    if not 0 <= point < per_mass:
        raise CliError(f"--point {point}: out of range 0..{per_mass - 1} (the points of one payload mass)")
    idx = np.unravel_index(point, rest) if rest else ()
    where = {}
    for d, i in zip(names[1:], idx):
        c = np.asarray(sc.coords[d])
        where[d] = {"index": int(i), "value": jsonable(c[int(i)])}
    return point, where, [m * per_mass + point for m in range(dims["mass"])]


def cmd_single(args: argparse.Namespace) -> int:
    sc = _load(args.scenario)
    if sc.kind != args.command:
        raise CliError(f"{args.scenario}: a {sc.kind} scenario; use `spacearm {sc.kind}`")
    point, where, flat = point_of(sc, args.point)
    legend = {int(k): v for k, v in sc.status_legend.items()}
    units = {name: u for name, _, u, _ in sc.outputs}
    results = []
    for m, i in zip(np.asarray(sc.coords["mass"]), flat):
        r = sc.evaluate_point(int(i))
        status = int(np.asarray(r["status"]))
        results.append({"mass": float(m), "flat_index": int(i), "status": status, "status_text": legend.get(status, "?"),
                        **{k: jsonable(np.asarray(v)) for k, v in r.items() if k != "status"}})
    doc = {
        "scenario": sc.path,
        "kind": sc.kind,
        "frame": sc.frame,
        "robot": getattr(sc.robot, "name", None),
        "dims": dict(sc.dims),
        "n_points": int(sc.n_points),
        "point": {"index": point, "coords": where},
        "units": units,
        "status_legend": {str(k): v for k, v in sorted(legend.items())},
        "results": results,
    }
    sys.stdout.write(dumps(doc) + "\n")
    return 0


def dumps(doc: Any) -> str:
    """JSON with one key per line and each list of numbers on one line."""
    text = json.dumps(doc, indent=1, ensure_ascii=False)
    return re.sub(r"\[\s+([-+0-9.eE, \n]*?|[^\[\]{}\"]*?)\s+\]", lambda m: "[" + " ".join(m.group(1).split()) + "]", text)


# --- plot ----------------------------------------------------------------------------------


def cmd_plot(args: argparse.Namespace) -> int:
    from .map_plot import write_figures
    from .maps import open_map

    store = Path(args.map)
    if not store.exists():
        raise CliError(f"{store}: no such map store")
    ds = open_map(store)
    if not bool(ds.done.all()):
        print(f"spacearm plot: {store} is incomplete ({int(ds.done.sum())}/{ds.sizes['chunk']} chunks); "
              "points not computed yet are drawn as failed", file=sys.stderr)
    for f in write_figures(ds, Path(args.out), orientation_index=args.orientation):
        print(f)
    return 0


# --- the parser ----------------------------------------------------------------------------


def _nonneg(text: str) -> int:
    v = int(text)
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text}")
    return v


def _positive(text: str) -> int:
    v = int(text)
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text}")
    return v


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="spacearm", description="Mission studies of free-flying space manipulators from a scenario file (TOML).",
                                epilog="Exit codes: 0 ok, 2 bad scenario/argument, 130 interrupted.")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", required=True)

    m = sub.add_parser("map", help="evaluate every point of a scenario on Dask into a zarr store (resumable)",
                       description="Evaluate every point of SCENARIO on Dask, streaming the results into the zarr store --out. "
                                   "Run again with the same --out to compute only the chunks not done yet.")
    m.add_argument("scenario", metavar="SCENARIO", help="scenario file (TOML)")
    m.add_argument("--out", required=True, metavar="MAP.zarr", help="zarr store to write (resumed if it holds this scenario's map)")
    where = m.add_mutually_exclusive_group()
    where.add_argument("--workers", type=_positive, metavar="N", help="worker processes of the local cluster (default: one per core)")
    where.add_argument("--scheduler", metavar="ADDRESS", help="a running dask scheduler, e.g. tcp://host:8786, instead of a local cluster")
    m.add_argument("--chunk-size", type=_positive, metavar="K", help="points per task (default: about 0.5 s of work, from a timing)")
    m.add_argument("--overwrite", action="store_true", help="replace an existing map store at --out")
    m.add_argument("--no-progress", action="store_true", help="no progress line on stderr")
    m.set_defaults(func=cmd_map)

    for kind, what in (("release", "releasing"), ("capture", "capturing")):
        s = sub.add_parser(kind, help=f"single-point {kind} study: each payload mass at one point, JSON on stdout",
                           description=f"The {kind} study of SCENARIO (a {kind} scenario) at one point of its grid or posture list "
                                       f"for each payload mass ({what} it there), printed as one JSON object: the scenario summary, "
                                       "the point's coordinates, and per mass every output (status, q, tau, cost, ...). "
                                       "NaN (a failed point) is null, infinities are \"inf\"/\"-inf\".")
        s.add_argument("scenario", metavar="SCENARIO", help="scenario file (TOML)")
        s.add_argument("--point", type=_nonneg, metavar="I",
                       help="flat index of the point among the points of one mass (C order over the dims after mass); "
                            "default: the centre point (each dim at size // 2)")
        s.set_defaults(func=cmd_single)

    pl = sub.add_parser("plot", help="PNG heatmaps of a map store",
                        description="Draw the map in MAP.zarr as PNGs under --out: per payload mass, x-y heatmaps of the torque "
                                    "measure and of ime_length (failed points masked and marked), and the cost against mass at "
                                    "the centre point. Prints the file names.")
    pl.add_argument("map", metavar="MAP.zarr", help="map store written by `spacearm map`")
    pl.add_argument("--out", required=True, metavar="DIR", help="folder for the PNGs (created)")
    pl.add_argument("--orientation", type=_nonneg, default=0, metavar="I", help="hand orientation index of a grid map (default 0)")
    pl.set_defaults(func=cmd_plot)
    return p


def main(argv: Optional[List[str]] = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (CliError, ValueError, FileExistsError) as e:
        # spacearm.ScenarioError is a ValueError: its message is "file:line: key: ...".
        print(f"spacearm {args.command}: error: {e}", file=sys.stderr)
        return EXIT_USAGE
    except BrokenPipeError:  # stdout closed early (`spacearm plot ... | head`)
        sys.stderr.close()
        return 0
    except OSError as e:
        print(f"spacearm {args.command}: error: {e.filename or ''}: {e.strerror or e}", file=sys.stderr)
        return EXIT_USAGE
    except ImportError as e:
        print(f"spacearm {args.command}: error: {e}", file=sys.stderr)
        return EXIT_USAGE


if __name__ == "__main__":
    sys.exit(main())
