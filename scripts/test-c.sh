#!/usr/bin/env bash
# Builds the C ABI (crates/spacearm-c), compiles examples/c/release.c and examples/c/capability.c
# against include/spacearm.h and the static library with the system C compiler, checks the
# release example's numbers against the Rust example release_7dof (1e-9 relative), runs the
# capability example (its own bit-for-bit checks: sa_free_flying_ime = sa_capability, batch =
# loop of single calls, refusals) and runs both under valgrind (no errors, no leaks).
# Needs cargo, cc, python3 and valgrind.
set -euo pipefail
cd "$(dirname "$0")/.."

cargo build --release -p spacearm-c
target_dir=$(cargo metadata --format-version 1 --no-deps | python3 -c 'import json, sys; print(json.load(sys.stdin)["target_directory"])')
out="$target_dir/c"
mkdir -p "$out"

# Static link: no rpath or LD_LIBRARY_PATH needed. Rust's std needs pthread, dl and m.
for example in release capability; do
    cc -std=c99 -O2 -g -Wall -Wextra -Werror -pedantic -Iinclude "examples/c/$example.c" "$target_dir/release/libspacearm_c.a" -lpthread -ldl -lm -o "$out/$example"
done
# The header must also compile as C++ (cbindgen cpp_compat) when a C++ compiler is there.
if command -v c++ >/dev/null; then
    echo '#include "spacearm.h"
int main() { return sa_last_error_message() == nullptr; }' >"$out/header_check.cpp"
    c++ -std=c++11 -fsyntax-only -Wall -Wextra -Werror -Iinclude "$out/header_check.cpp"
fi

"$out/release"
"$out/capability"
"$out/release" --json >"$out/release.json"
cargo run --release --quiet --example release_7dof -- --json --no-optimize >"$out/release_7dof.json"

python3 - "$out/release.json" "$out/release_7dof.json" <<'PY'
import json, sys
c = json.load(open(sys.argv[1]))
r = json.load(open(sys.argv[2]))
k = r["fig13"]["masses"].index(100.0)
A = r["fig13"]["A"]
checks = [("tau", c["tau"], A["tau"][k]), ("sum_abs_tau", [c["sum_abs_tau"]], [A["sum_abs_tau"][k]]),
          ("along_x", [c["along_x"]], [r["fig12"]["A"]["along_x"]]), ("semi_axes", c["semi_axes"], r["fig12"]["A"]["semi_axes"])]
bad = 0
for name, got, want in checks:
    assert len(got) == len(want), (name, got, want)
    scale = max(abs(x) for x in want)
    for i, (g, w) in enumerate(zip(got, want)):
        # 1e-9 relative; entries that are zero in exact arithmetic (tau_1, tau_3, ...) are compared
        # with 1e-9 of a thousandth of the vector's largest entry.
        if abs(g - w) > 1e-9 * max(abs(w), scale * 1e-3):
            print(f"MISMATCH {name}[{i}]: C {g!r} vs Rust {w!r}")
            bad += 1
print(f"C vs Rust release_7dof (100 kg, posture A): tau {c['tau']}, sum|tau| {c['sum_abs_tau']:.6f}, along +x {c['along_x']:.6f}")
print(f"{len(checks)} checks (tau, sum_abs_tau, along_x, semi_axes), {bad} mismatching entries")
sys.exit(1 if bad else 0)
PY

if ! command -v valgrind >/dev/null; then
    echo "valgrind not found: installing it (Debian package)" >&2
    (apt-get install -y -q valgrind || sudo apt-get install -y -q valgrind) >/dev/null
fi
# sa_capability_batch runs on rayon's global thread pool, whose worker threads are started by
# the first batch and live until the process exits (by design: rayon never joins them). At exit
# valgrind sees those running threads' thread-local storage (glibc's dtv, allocated by
# pthread_create) as "possibly lost": exactly that record, and nothing else, is suppressed.
cat >"$out/rayon.supp" <<'SUPP'
{
   rayon_global_pool_threads_live_until_exit
   Memcheck:Leak
   match-leak-kinds: possible
   ...
   fun:_dl_allocate_tls
   ...
   fun:pthread_create*
   ...
   fun:*rayon_core*registry*Registry*new*
}
SUPP
valgrind --quiet --error-exitcode=1 --leak-check=full "$out/release" >/dev/null
valgrind --quiet --error-exitcode=1 --leak-check=full --suppressions="$out/rayon.supp" "$out/capability" >/dev/null
echo "test-c: OK (the C release example matches the Rust example to 1e-9; the capability example's checks pass; valgrind clean)"
