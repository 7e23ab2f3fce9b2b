#!/usr/bin/env bash
# spacearm vs Pinocchio vs dynibo on sat7, on the same 1024 random states: builds the C++ bench
# (build.sh), writes the states with spacearm's results (the bench_states example of
# spacearm-dynamics), runs `cargo bench --bench peers` (spacearm and dynibo, interleaved) and the
# C++ bench (which cross-checks Pinocchio against spacearm's results before timing), both pinned to
# one core, and prints a markdown table of the medians (ns per call).
#
#   benches/pinocchio/compare.sh [--no-cargo] [--no-build] [--peers FILE] [--sat7] [--lib]
#                                [--cpu N] [--venv DIR] [--json FILE]
#
#   --no-cargo   run no cargo at all: reuse the state files and the peers output of an earlier
#                run (target/pinocchio-bench/{states_fixed,states_floating,peers}.txt)
#   --no-build   reuse target/pinocchio-bench/bench as built
#   --peers FILE read the output of `cargo bench --bench peers` from FILE instead of running it
#   --sat7       also run `cargo bench --bench sat7 -- jstar_hstar` (criterion) for the spacearm
#                number of the jstar_hstar row (else taken from earlier criterion results, if any)
#   --lib        also build and run bench-lib (the wheel's precompiled algorithms) as an extra column
#   --cpu N      the core every timed run is pinned to with taskset (default 1; `none`: no pinning)
#   --venv DIR   the venv with `pin` (passed to build.sh; or $PIN_BENCH_VENV)
#   --json FILE  also write the Pinocchio results (bench --json) to FILE
set -euo pipefail

die() { echo "compare.sh: error: $*" >&2; exit 1; }
log() { echo "compare.sh: $*" >&2; }

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
out="$root/target/pinocchio-bench"
run_cargo=1 build=1 lib=0 sat7=0 json_out="" peers_in="" cpu=1
build_args=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --no-cargo) run_cargo=0; shift ;;
    --no-build) build=0; shift ;;
    --peers) [[ $# -ge 2 ]] || die "--peers needs a file"; peers_in="$2"; shift 2 ;;
    --sat7) sat7=1; shift ;;
    --lib) lib=1; shift ;;
    --cpu) [[ $# -ge 2 ]] || die "--cpu needs a core number or 'none'"; cpu="$2"; shift 2 ;;
    --venv) [[ $# -ge 2 ]] || die "--venv needs a directory"; build_args+=(--venv "$2"); shift 2 ;;
    --json) [[ $# -ge 2 ]] || die "--json needs a file"; json_out="$2"; shift 2 ;;
    -h|--help) sed -n '2,22p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) die "unknown argument '$1' (see --help)" ;;
  esac
done
[[ $run_cargo == 1 || $sat7 == 0 ]] || die "--sat7 runs cargo: not with --no-cargo"
command -v python3 >/dev/null || die "python3 is needed"

pin=()
if [[ "$cpu" != none ]]; then
  if command -v taskset >/dev/null; then
    pin=(taskset -c "$cpu")
  else
    log "warning: no taskset: the benches run unpinned"
  fi
fi
export CARGO_INCREMENTAL="${CARGO_INCREMENTAL:-0}"

if [[ $build == 1 ]]; then
  variant=header; [[ $lib == 1 ]] && variant=both
  "$here/build.sh" ${build_args[@]+"${build_args[@]}"} --variant "$variant"
fi
[[ -x "$out/bench" ]] || die "no $out/bench (run build.sh, or drop --no-build)"
[[ $lib == 0 || -x "$out/bench-lib" ]] || die "no $out/bench-lib (run build.sh --variant lib)"
mkdir -p "$out"

fixed="$out/states_fixed.txt" floating="$out/states_floating.txt" peers_txt="$out/peers.txt"
if [[ $run_cargo == 1 ]]; then
  command -v cargo >/dev/null || die "cargo not found (or pass --no-cargo)"
  log "writing the states: cargo run -q -p spacearm-dynamics --example bench_states"
  for b in fixed floating; do
    (cd "$root" && cargo run -q -p spacearm-dynamics --example bench_states -- --base "$b" "$out/states_$b.txt") \
      || die "writing the $b states failed"
  done
fi
[[ -f "$fixed" && -f "$floating" ]] || die "no $fixed / $floating (run without --no-cargo)"

if [[ -n "$peers_in" ]]; then
  [[ -f "$peers_in" ]] || die "no peers output $peers_in"
  peers_txt="$peers_in"
elif [[ $run_cargo == 1 ]]; then
  log "${pin[*]:-} cargo bench --bench peers (output saved to $peers_txt)"
  (cd "$root" && cargo bench --bench peers --no-run) >&2 || die "building the peers bench failed"
  (cd "$root" && ${pin[@]+"${pin[@]}"} cargo bench -q --bench peers) >"$peers_txt.tmp" \
    || die "cargo bench --bench peers failed"
  mv "$peers_txt.tmp" "$peers_txt"
fi
[[ -f "$peers_txt" ]] || die "no peers output $peers_txt (run without --no-cargo, or pass --peers FILE)"

if [[ -n "${CARGO_TARGET_DIR:-}" ]]; then
  criterion="$CARGO_TARGET_DIR/criterion"
  [[ "$criterion" = /* ]] || criterion="$root/$criterion"
else
  criterion="$root/target/criterion"
fi
if [[ $sat7 == 1 ]]; then
  log "${pin[*]:-} cargo bench --bench sat7 -- jstar_hstar (criterion results in $criterion)"
  (cd "$root" && cargo bench --bench sat7 --no-run) >&2 || die "building the sat7 bench failed"
  (cd "$root" && ${pin[@]+"${pin[@]}"} cargo bench --bench sat7 -- jstar_hstar) >&2 \
    || die "cargo bench --bench sat7 failed"
fi

pin_txt="$out/pinocchio.txt" lib_txt="$out/pinocchio-lib.txt"
rm -f "$lib_txt"
log "${pin[*]:-} $out/bench --fixed $fixed --floating $floating"
${pin[@]+"${pin[@]}"} "$out/bench" --fixed "$fixed" --floating "$floating" >"$pin_txt" \
  || die "$out/bench failed (exit 3: Pinocchio and spacearm disagree on the states, see above)"
if [[ $lib == 1 ]]; then
  log "${pin[*]:-} $out/bench-lib"
  ${pin[@]+"${pin[@]}"} "$out/bench-lib" --fixed "$fixed" --floating "$floating" >"$lib_txt" \
    || die "$out/bench-lib failed"
fi
if [[ -n "$json_out" ]]; then
  ${pin[@]+"${pin[@]}"} "$out/bench" --fixed "$fixed" --floating "$floating" --json >"$json_out" \
    || die "$out/bench --json failed"
fi

python3 - "$peers_txt" "$pin_txt" "$lib" "$lib_txt" "$criterion" <<'EOF'
import json, os, re, sys

peers_txt, pin_txt, lib, lib_txt, criterion = sys.argv[1], sys.argv[2], sys.argv[3] == "1", sys.argv[4], sys.argv[5]

# (row as in benches/peers.rs, Pinocchio bench name)
ROWS = []
for base in ("fixed", "floating"):
    for row, name in (("RNEA", "rnea"), ("CRBA", "crba"), ("ABA", "aba"), ("Jacobian", "jacobian"),
                      ("gravity G(q)", "gravity"), ("C(q,q̇)q̇", "coriolis")):
        ROWS.append((f"{base} {row}", f"{name}/sat7_{base}"))
ROWS.append(("jstar_hstar", "jstar_hstar/sat7"))
# Pinocchio-only variants, shown under the row of the same algorithm (spacearm in parentheses).
EXTRA = {"crba": ("crba_world", "crba_symmetric"), "aba": ("aba_world",)}

def read_peers(path):
    rows, text = {}, open(path).read()
    for m in re.finditer(r"^\| ([^|]+?) \| ([0-9.]+) \| ([0-9.]+) \| ([0-9.]+) \|$", text, re.M):
        rows[m.group(1)] = (float(m.group(2)), float(m.group(3)))
    head = [l for l in text.splitlines() if l.startswith("sat7 ")]
    return rows, head[0] if head else None

def read_bench(path):
    res, notes = {}, []
    if not os.path.exists(path):
        return res, notes
    for line in open(path):
        line = line.strip()
        if line.startswith("# "):
            notes.append(line[2:])
        elif line:
            name, ns = line.split()
            res[name] = float(ns)
    return res, notes

def criterion_median(root, full_id):
    # <target>/criterion/<dir>/new/{benchmark,estimates}.json: the median point estimate (ns).
    for dirpath, _, filenames in os.walk(root):
        if os.path.basename(dirpath) != "new" or "benchmark.json" not in filenames:
            continue
        try:
            with open(os.path.join(dirpath, "benchmark.json")) as f:
                if json.load(f)["full_id"] != full_id:
                    continue
            with open(os.path.join(dirpath, "estimates.json")) as f:
                return json.load(f)["median"]["point_estimate"]
        except (OSError, KeyError, ValueError):
            continue
    return None

peers, peers_head = read_peers(peers_txt)
if not peers:
    sys.exit(f"compare.sh: no table in the peers output {peers_txt}")
pin, notes = read_bench(pin_txt)
pin_lib = read_bench(lib_txt)[0] if lib else {}

ns = lambda x: "—" if x is None else f"{x:.0f}"
def best(sa, cands):
    cands = [(v, k) for k, v in cands if v is not None]
    if sa is None or not cands:
        return "—"
    v, k = min(cands)
    return f"{sa / v:.2f} ({k})"

head = "| row | spacearm | Pinocchio | dynibo | best peer ratio |"
sep = "|---|---|---|---|---|"
if lib:
    head += " Pinocchio, wheel .so |"
    sep += "---|"
print(head)
print(sep)
notes_out = []
for row, name in ROWS:
    sa, dy = peers.get(row, (None, None))
    if row == "jstar_hstar" and os.path.isdir(criterion):
        sa = criterion_median(criterion, name)
        if sa is not None:
            notes_out.append("jstar_hstar: spacearm from criterion (`cargo bench --bench sat7`), not from peers")
    p = pin.get(name)
    if p is None and sa is None and dy is None:
        continue
    line = f"| {row} | {ns(sa)} | {ns(p)} | {ns(dy)} | {best(sa, [('Pinocchio', p), ('dynibo', dy)])} |"
    if lib:
        line += f" {ns(pin_lib.get(name))} |"
    print(line)
    alg, rest = name.split("/")
    for extra in EXTRA.get(alg, ()):
        p2 = pin.get(f"{extra}/{rest}")
        if p2 is None:
            continue
        line = f"| {row}, Pinocchio `{extra}` | ({ns(sa)}) | {ns(p2)} | | {best(sa, [('Pinocchio', p2)])} |"
        if lib:
            line += f" {ns(pin_lib.get(f'{extra}/{rest}'))} |"
        print(line)
print()
if peers_head:
    print(f"spacearm, dynibo: {peers_head.rstrip(';')} (benches/peers.rs, {peers_txt}).")
print("Pinocchio: the same states, one state per call; median over 30 batches of whole passes (≈ 5 ms)")
print("of the mean ns per call, in its own process after the peers run. best peer ratio = spacearm /")
print("the faster peer (< 1: spacearm faster). Floating C(q,q̇)q̇ and jstar_hstar have no peers row.")
for n in dict.fromkeys(notes_out):
    print(n + ".")
print("\nPinocchio: batch ranges (min–max ns per call), the cross-check against spacearm's results in")
print("the state files (worst relative difference per row, abort above 1e-9), sanity numbers:")
for n in notes:
    print(f"    {n}")
EOF
