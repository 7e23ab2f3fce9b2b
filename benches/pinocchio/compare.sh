#!/usr/bin/env bash
# spacearm vs Pinocchio on sat7: builds the C++ bench (build.sh), runs `cargo bench --bench sat7`
# (criterion) and the C++ bench, and prints a markdown table of the medians.
#
#   benches/pinocchio/compare.sh [--no-cargo] [--no-build] [--lib] [--venv DIR] [--json FILE]
#
#   --no-cargo   reuse the criterion results already under $CARGO_TARGET_DIR/criterion
#                (else target/criterion) instead of running cargo bench
#   --no-build   reuse target/pinocchio-bench/bench as built
#   --lib        also build and run bench-lib (the wheel's precompiled algorithms) as an extra column
#   --venv DIR   the venv with `pin` (passed to build.sh; or $PIN_BENCH_VENV)
#   --json FILE  also write the Pinocchio results (bench --json) to FILE
set -euo pipefail

die() { echo "compare.sh: error: $*" >&2; exit 1; }
log() { echo "compare.sh: $*" >&2; }

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
out="$root/target/pinocchio-bench"
run_cargo=1 build=1 lib=0 json_out=""
build_args=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --no-cargo) run_cargo=0; shift ;;
    --no-build) build=0; shift ;;
    --lib) lib=1; shift ;;
    --venv) [[ $# -ge 2 ]] || die "--venv needs a directory"; build_args+=(--venv "$2"); shift 2 ;;
    --json) [[ $# -ge 2 ]] || die "--json needs a file"; json_out="$2"; shift 2 ;;
    -h|--help) sed -n '2,14p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) die "unknown argument '$1' (see --help)" ;;
  esac
done
command -v python3 >/dev/null || die "python3 is needed"

if [[ $build == 1 ]]; then
  variant=header; [[ $lib == 1 ]] && variant=both
  "$here/build.sh" ${build_args[@]+"${build_args[@]}"} --variant "$variant"
fi
[[ -x "$out/bench" ]] || die "no $out/bench (run build.sh, or drop --no-build)"
[[ $lib == 0 || -x "$out/bench-lib" ]] || die "no $out/bench-lib (run build.sh --variant lib)"

if [[ -n "${CARGO_TARGET_DIR:-}" ]]; then
  criterion="$CARGO_TARGET_DIR/criterion"
  [[ "$criterion" = /* ]] || criterion="$root/$criterion"
else
  criterion="$root/target/criterion"
fi
if [[ $run_cargo == 1 ]]; then
  command -v cargo >/dev/null || die "cargo not found (or pass --no-cargo)"
  log "cargo bench --bench sat7 (criterion results in $criterion)"
  (cd "$root" && cargo bench --bench sat7) >&2 || die "cargo bench --bench sat7 failed"
fi
[[ -d "$criterion" ]] || die "no criterion results in $criterion (run without --no-cargo, or set CARGO_TARGET_DIR)"

pin_txt="$(mktemp)"; lib_txt="$(mktemp)"
trap 'rm -f "$pin_txt" "$lib_txt"' EXIT
log "running $out/bench"
"$out/bench" >"$pin_txt" || die "$out/bench failed"
if [[ $lib == 1 ]]; then
  log "running $out/bench-lib"
  "$out/bench-lib" >"$lib_txt" || die "$out/bench-lib failed"
fi
if [[ -n "$json_out" ]]; then
  "$out/bench" --json >"$json_out" || die "$out/bench --json failed"
fi

python3 - "$criterion" "$pin_txt" "$lib" "$lib_txt" <<'EOF'
import json, os, sys

criterion, pin_txt, lib, lib_txt = sys.argv[1], sys.argv[2], sys.argv[3] == "1", sys.argv[4]
NAMES = [f"{alg}/sat7_{b}" for b in ("fixed", "floating") for alg in ("rnea", "crba", "aba", "jacobian")]
NAMES.append("jstar_hstar/sat7")
# Pinocchio-only variants: shown against the spacearm bench of the same algorithm.
EXTRA = {"crba_world": "crba", "crba_symmetric": "crba", "aba_world": "aba"}

def read_bench(path):
    res, sanity = {}, []
    with open(path) as f:
        for line in f:
            line = line.strip()
            if line.startswith("# sanity "):
                sanity.append(line[len("# sanity "):])
            elif line and not line.startswith("#"):
                name, ns = line.split()
                res[name] = float(ns)
    return res, sanity

def criterion_results(root):
    # criterion writes <target>/criterion/<dir>/new/{benchmark,estimates}.json, <dir> being the
    # bench id with '/' turned into '_' (criterion 0.5+) or nested folders (older): map the
    # full_id of benchmark.json to the median point estimate (ns) of estimates.json.
    out = {}
    for dirpath, dirnames, filenames in os.walk(root):
        if os.path.basename(dirpath) != "new" or "benchmark.json" not in filenames:
            continue
        try:
            with open(os.path.join(dirpath, "benchmark.json")) as f:
                full_id = json.load(f)["full_id"]
            with open(os.path.join(dirpath, "estimates.json")) as f:
                out[full_id] = json.load(f)["median"]["point_estimate"]
        except (OSError, KeyError, ValueError):
            continue
    return out

rust = criterion_results(criterion)
criterion_median = rust.get

pin, sanity = read_bench(pin_txt)
pin_lib = read_bench(lib_txt)[0] if lib else {}
rows = []
for name in NAMES:
    rows.append((name, name))
    group, rest = name.split("/")
    for extra, base in EXTRA.items():
        if base == group and f"{extra}/{rest}" in pin:
            rows.append((f"{extra}/{rest}", name))

us = lambda ns: "—" if ns is None else f"{ns / 1000:.3f}"
ratio = lambda a, b: "—" if a is None or b is None else f"{a / b:.2f}"
head = "| name | spacearm (µs) | Pinocchio (µs) | ratio |"
sep = "| --- | ---: | ---: | ---: |"
if lib:
    head += " Pinocchio, wheel .so (µs) | ratio |"
    sep += " ---: | ---: |"
print(head)
print(sep)
missing = []
for shown, rust_name in rows:
    rs = criterion_median(rust_name)
    if rs is None:
        missing.append(rust_name)
    p = pin.get(shown)
    line = f"| {shown} | {us(rs) if shown == rust_name else '(' + us(rs) + ')'} | {us(p)} | {ratio(rs, p)} |"
    if lib:
        pl = pin_lib.get(shown)
        line += f" {us(pl)} | {ratio(rs, pl)} |"
    print(line)
print()
print("ratio = spacearm / Pinocchio (> 1: Pinocchio faster). Medians: criterion's median point")
print("estimate; Pinocchio: median of 30 batches. Rows in parentheses: a Pinocchio variant against")
print("the spacearm bench of the same algorithm.")
if missing:
    print(f"\nno criterion result for: {', '.join(sorted(set(missing)))} (looked in {criterion})")
print("\nSanity (Pinocchio, not timed):")
for s in sanity:
    print(f"    {s}")
EOF
