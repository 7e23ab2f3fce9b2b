#!/usr/bin/env bash
# Runs every test of spacearm from a fresh clone: the Rust workspace (unit, integration,
# doc tests, benchmarks in test mode), the example programs end to end, the Python wheel's
# pytest suite against Pinocchio (own venv under target/venv) and the C ABI (valgrind).
# Usage: bash scripts/test-all.sh
set -euo pipefail
cd "$(dirname "$0")/.."

command -v cargo >/dev/null || { echo "cargo is required (Rust 1.89 or newer)" >&2; exit 1; }

# One build for every target (unit, integration, examples, benchmarks in criterion's test mode):
# separate `cargo test` and `cargo test --benches` runs resolve different feature sets for the
# proc-macro crates (the benches do not build the pyo3 crate) and rebuild the tree twice.
echo "== cargo test (workspace: unit, integration, examples; benchmarks run once in test mode) =="
cargo test --workspace --all-targets

echo "== doc tests =="
cargo test --workspace --doc

echo "== examples end to end =="
out=target/ci
mkdir -p "$out"
cargo run --release --quiet --example jumping_leg -- --json --out "$out/jumping_leg" > "$out/jumping_leg.json"
python3 scripts/check_example_json.py "$out/jumping_leg.json" \
  fig3.ime.along_x fig3.ime.along_z fig3.dme.along_x fig3.dme.along_z fig3.mfe.along_x fig3.mfe.along_z \
  fig4.phi1 fig4.ime_z fig4.peak_phi1 fig5.dme_z \
  fig8.t fig8.hip_z fig8.phi1 fig8.phi2 fig8.normal_force fig8.tangential_force fig8.liftoff_time fig8.height \
  fig9.phi1 fig9.height fig9.liftoff_time fig9.peak_phi1 \
  fig3.polytope.vertices fig3.polytope.volume fig3.polytope.length_along_push fig3.polytope.ime_to_polytope_length_ratio
python3 - "$out/jumping_leg.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
f8, f9 = d["fig8"], d["fig9"]
assert len(f8["t"]) == len(f8["in_contact"]) == len(f8["hip_z"]) and f8["in_contact"][0] and not f8["in_contact"][-1]
assert len(f9["phi1"]) == 66 and f9["peak_phi1"] in f9["phi1"]
assert all(h >= 0 for h in f9["height"])
print("jumping_leg.json: Figs. 8-9 consistent")
# The exact IME polygon (docs/theory.md §7) contains the ellipse: along the push, from the
# ellipse's centre, the ratio of their lengths is in (0, 1].
p = d["fig3"]["polytope"]
assert p["vertices"] >= 3 and len(p["boundary"]) == p["vertices"] and p["volume"] > 0, p
assert 0 < p["ime_to_polytope_length_ratio"] <= 1 + 1e-9, p["ime_to_polytope_length_ratio"]
assert abs(p["ime_length_along_push"] - d["fig3"]["ime"]["along_z"]) <= 1e-9 * d["fig3"]["ime"]["along_z"], p
print("jumping_leg.json: Fig. 3 polytope contains the IME along the push")
PY
grep -q "exact IME polytope" "$out/jumping_leg/fig3.svg" || { echo "fig3.svg: no polytope outline" >&2; exit 1; }
for f in fig3 fig4 fig5 fig6 fig7 fig8 fig9; do
  test -s "$out/jumping_leg/$f.svg" || { echo "missing $out/jumping_leg/$f.svg" >&2; exit 1; }
done
cargo run --release --quiet --example release_7dof -- --json --out "$out/release_7dof" > "$out/release_7dof.json"
python3 scripts/check_example_json.py "$out/release_7dof.json" \
  postures.A.q postures.B.q fig12.A.semi_axes fig12.A.along_x fig12.B.semi_axes fig12.B.along_x \
  fig13.masses fig13.payloads.0.mass fig13.payloads.0.com fig13.payloads.0.inertia fig13.payloads.0.accel \
  fig13.A.tau fig13.A.sum_abs_tau fig13.A.efficiency fig13.B.tau fig13.B.sum_abs_tau fig13.B.efficiency \
  fig12.A.polytope.vertices fig12.A.polytope.volume fig12.A.polytope.length_along_push fig12.A.polytope.ime_to_polytope_length_ratio \
  fig12.B.polytope.vertices fig12.B.polytope.volume fig12.B.polytope.length_along_push fig12.B.polytope.ime_to_polytope_length_ratio
python3 - "$out/release_7dof.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
assert d["model_urdf"].endswith("examples/models/sat7.urdf") and d["frame"] == "hand", (d["model_urdf"], d["frame"])
assert len(d["fig13"]["payloads"]) == len(d["fig13"]["masses"]) == len(d["fig13"]["A"]["tau"])
assert all(a < b for a, b in zip(d["fig13"]["A"]["sum_abs_tau"], d["fig13"]["B"]["sum_abs_tau"])), "posture A must need less torque"
print("release_7dof.json: model_urdf, frame, payload table consistent")
# The exact IME polytopes (docs/theory.md §7) contain the ellipsoids: along the push, from the
# ellipsoid's centre, the ratio of their lengths is in (0, 1]; the x-z section is a polygon.
for k in ("A", "B"):
    f = d["fig12"][k]
    p = f["polytope"]
    assert p["vertices"] > 6 and p["volume"] > 0, (k, p["vertices"], p["volume"])
    assert 0 < p["ime_to_polytope_length_ratio"] <= 1 + 1e-9, (k, p["ime_to_polytope_length_ratio"])
    assert abs(p["ime_length_along_push"] - f["along_x"]) <= 1e-9 * f["along_x"], (k, p["ime_length_along_push"], f["along_x"])
    x = p["xz_section"]
    assert x["vertices"] >= 3 and len(x["boundary"]) == x["vertices"] and x["area"] > 0, (k, x["vertices"], x["area"])
print("release_7dof.json: Fig. 12 polytopes contain the IMEs along the push")
PY
grep -q "exact polytope" "$out/release_7dof/fig12.svg" || { echo "fig12.svg: no polytope outline" >&2; exit 1; }
for f in fig12 fig13; do
  test -s "$out/release_7dof/$f.svg" || { echo "missing $out/release_7dof/$f.svg" >&2; exit 1; }
done
# Fig. 13 marks the postures that exceed a torque limit (sat7's A and B above ~600 kg).
grep -q "exceeds a torque limit" "$out/release_7dof/fig13.svg" || { echo "fig13.svg: no torque-limit markers" >&2; exit 1; }
# --urdf/--frame on another robot: the two-arm satellite, left hand.
cargo run --release --quiet --example release_7dof -- --urdf crates/spacearm-model/tests/data/two_arm.urdf --frame left_tool --out "$out/release_two_arm" > "$out/release_two_arm.txt"
cargo run --release --quiet --example free_flying > "$out/free_flying.txt"
grep -q "payload released" "$out/free_flying.txt" || { echo "free_flying example: unexpected output" >&2; exit 1; }
cargo run --release --quiet --example capture_7dof -- --json > "$out/capture_7dof.json"
python3 - "$out/capture_7dof.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
rows = {r["posture"]: r for r in d["rows"]}
a = rows["posture A"]
for r in d["optimized"]:
    res = r["result"]
    # Feasible; Optimal when the KKT residual is below its tolerance (Stalled / MaxIterations: not
    # certified, still holding the grasp pose and no worse than the start, checked below).
    assert res["status"] in ("Optimal", "MaxIterations", "Stalled"), r
    assert res["residuals"]["hand_position"] <= 1e-5, res["residuals"]
assert rows["torque Σ|τ|"]["sum_abs_tau"] <= a["sum_abs_tau"] + 1e-9
assert rows["effective mass"]["effective_mass"] <= a["effective_mass"] + 1e-9
assert rows["IME length"]["ime_along_brake"] >= a["ime_along_brake"] - 1e-9
c = d["capture"]
assert c["target"]["mass"] == 100.0 and len(c["target"]["twist"]) == 6
for k in ("A", "B", "optimized_torque", "optimized_effective_mass"):
    p = c[k]
    assert len(p["q"]) == 7 and len(p["impulse"]) == 6 and len(p["base_twist_after"]) == 6 and len(p["joint_rates_after"]) == 7, k
    assert p["energy_lost"] > 0, (k, p["energy_lost"])
# docs/theory.md §6.1: with the joints braked the simulator's impulse along the approach d is
# v dᵀ(W·S)d, the capability crate's effective mass (d = -x, v = 0.05 m/s).
names = {"A": "posture A", "B": "posture B", "optimized_torque": "torque Σ|τ|", "optimized_effective_mass": "effective mass"}
for k, n in names.items():
    along = -c[k]["impulse_braked"][0]
    want = d["approach_speed"] * rows[n]["effective_mass"]
    assert abs(along - want) < 1e-9 * want, (k, along, want)
print("capture_7dof.json: each objective no worse than posture A, grasp pose held; capture impacts reported")
PY
echo "examples: 4 passed, 0 failed"

# The examples' command lines (clap): --help exits 0 and lists every option with its default;
# an unknown option or a value the parser rejects exits 2 naming it.
cli_checks=0
# expect_exit CODE NAME ARGS...: runs example NAME with ARGS (stdout and stderr to
# $out/cli.log) and fails unless it exits with CODE.
expect_exit() {
  local want=$1 name=$2 got=0
  shift 2
  cargo run --release --quiet --example "$name" -- "$@" > "$out/cli.log" 2>&1 || got=$?
  if [ "$got" -ne "$want" ]; then
    echo "$name $*: exit status $got, expected $want" >&2
    cat "$out/cli.log" >&2
    exit 1
  fi
  cli_checks=$((cli_checks + 1))
}
# expect_output TEXT...: every TEXT is in $out/cli.log (the last expect_exit's output).
expect_output() {
  local t
  for t in "$@"; do
    grep -qF -- "$t" "$out/cli.log" || { echo "missing in the output: $t" >&2; cat "$out/cli.log" >&2; exit 1; }
  done
}
expect_exit 0 release_7dof --help
expect_output "Usage: release_7dof" "--out <DIR>" "[default: target/figures/release_7dof]" "--json" "--urdf <PATH>" \
  "--frame <NAME>" "--qa <ANGLES>" "--qb <ANGLES>" "--builtin" "--no-optimize" \
  "--min-sigma <S>" "[default: 0.1]" "--starts <N>" "[default: 8]"
expect_exit 2 release_7dof --bogus
expect_output "'--bogus'"
expect_exit 2 release_7dof --starts abc
expect_output "'abc'" "--starts"
expect_exit 2 release_7dof --qa 1,x
expect_output "'1,x'" "--qa"
expect_exit 2 release_7dof --min-sigma -1
expect_output "'-1'" "--min-sigma"
expect_exit 2 release_7dof --builtin --urdf examples/models/sat7.urdf
# A robot without joints is refused with a message (it panicked in the SVD before issue 13).
printf '<robot name="one"><link name="base"><inertial><mass value="10"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link></robot>\n' > "$out/one_link.urdf"
expect_exit 2 release_7dof --urdf "$out/one_link.urdf"
expect_output "has no joints"
if grep -q "panicked" "$out/cli.log"; then echo "release_7dof panicked on a one-link robot" >&2; cat "$out/cli.log" >&2; exit 1; fi
expect_exit 0 jumping_leg --help
expect_output "Usage: jumping_leg" "--out <DIR>" "[default: target/figures/jumping_leg]" "--json" "--urdf <PATH>" "--mu <MU>" "--knee-torque <KNEE_TORQUE>" "--push-time <PUSH_TIME>"
expect_exit 2 jumping_leg --bogus
expect_output "'--bogus'"
expect_exit 0 capture_7dof --help
expect_output "Usage: capture_7dof" "--json" "--starts <N>" "[default: 16]"
expect_exit 2 capture_7dof --bogus
expect_output "'--bogus'"
expect_exit 2 capture_7dof --starts abc
expect_output "'abc'" "--starts"
# The map is deterministic: two runs of the same points give the same digest of every value.
expect_exit 0 scenario_map examples/scenarios/sat7_capture.toml --points 2 --digest
expect_output "digest " "of 70 values"
first=$(grep "^digest " "$out/cli.log")
expect_exit 0 scenario_map examples/scenarios/sat7_capture.toml --points 2 --digest
expect_output "$first"
echo "example command lines: $cli_checks passed, 0 failed"

echo "== Python wheel: build with maturin into target/venv, pytest against Pinocchio =="
bash scripts/test-python.sh

echo "== C ABI: header up to date, examples/c/release.c against the Rust numbers, valgrind =="
bash scripts/test-c.sh
