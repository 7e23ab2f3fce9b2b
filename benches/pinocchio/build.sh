#!/usr/bin/env bash
# Builds the Pinocchio side of the sat7 speed comparison (benches/pinocchio/bench.cpp) against
# the headers and shared libraries of the `pin` wheel (cmeel), into target/pinocchio-bench/.
#
#   benches/pinocchio/build.sh [--venv DIR] [--variant header|lib|both]
#
# Venv with `pin` (first that applies): --venv DIR, $PIN_BENCH_VENV, target/venv if it has pin,
# target/pin-bench-venv (created with `pip install pin==$PIN_VERSION` when missing).
#
# Variants:
#   header (default) -> target/pinocchio-bench/bench: every algorithm instantiated from the
#                       headers in bench.cpp, compiled with the flags below (-march=native).
#   lib              -> target/pinocchio-bench/bench-lib: -DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION
#                       (what CMake's pinocchio::pinocchio target sets), so rnea/crba/aba/... run
#                       the wheel's precompiled code in libpinocchio_default.so (generic x86-64).
#   both             -> both binaries.
#
# Environment: CXX (default g++), PIN_VERSION (default 4.1.0), EIGEN3_INCLUDE_DIR and
# URDFDOM_HEADERS_INCLUDE_DIR (optional), PIN_BENCH_EXTRA_CXXFLAGS (appended).
set -euo pipefail

die() { echo "build.sh: error: $*" >&2; exit 1; }
log() { echo "build.sh: $*" >&2; }

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
out="$root/target/pinocchio-bench"
pin_version="${PIN_VERSION:-4.1.0}"
venv="${PIN_BENCH_VENV:-}"
variant="header"

while [[ $# -gt 0 ]]; do
  case "$1" in
    --venv) [[ $# -ge 2 ]] || die "--venv needs a directory"; venv="$2"; shift 2 ;;
    --variant) [[ $# -ge 2 ]] || die "--variant needs header|lib|both"; variant="$2"; shift 2 ;;
    -h|--help) sed -n '2,20p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) die "unknown argument '$1' (see --help)" ;;
  esac
done
case "$variant" in header|lib|both) ;; *) die "--variant must be header, lib or both, not '$variant'" ;; esac

cxx="${CXX:-g++}"
command -v "$cxx" >/dev/null || die "no C++ compiler '$cxx' (set CXX, or install g++)"
command -v python3 >/dev/null || die "python3 is needed"

has_pin() { [[ -x "$1/bin/python" ]] && "$1/bin/python" -c 'import importlib.util as u, sys; sys.exit(u.find_spec("pinocchio") is None)' 2>/dev/null; }

if [[ -n "$venv" ]]; then
  [[ -x "$venv/bin/python" ]] || die "'$venv' is not a venv (no bin/python)"
  has_pin "$venv" || die "the venv '$venv' has no pinocchio module (pip install pin==$pin_version into it)"
elif has_pin "$root/target/venv"; then
  venv="$root/target/venv"
elif has_pin "$root/target/pin-bench-venv"; then
  venv="$root/target/pin-bench-venv"
else
  venv="$root/target/pin-bench-venv"
  log "no venv with pin given: creating $venv with pin==$pin_version"
  python3 -m venv "$venv" || die "python3 -m venv failed (on Debian/Ubuntu: apt-get install python3-venv)"
  "$venv/bin/python" -m pip install --quiet --upgrade pip || die "pip upgrade failed"
  "$venv/bin/python" -m pip install --quiet "pin==$pin_version" || die "pip install pin==$pin_version failed"
fi
py="$venv/bin/python"

have_version="$("$py" -c 'import importlib.metadata as m; print(m.version("pin"))' 2>/dev/null || echo unknown)"
[[ "$have_version" == "$pin_version" ]] || log "warning: the venv has pin $have_version, not $pin_version"

# cmeel.prefix: the pinocchio Python package lives in cmeel.prefix/lib/pythonX.Y/site-packages.
prefix="$("$py" - <<'EOF'
import importlib.util, pathlib, sys, sysconfig
spec = importlib.util.find_spec("pinocchio")
for p in pathlib.Path(spec.origin).resolve().parents:
    if p.name == "cmeel.prefix":
        print(p); sys.exit(0)
p = pathlib.Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix"
if p.is_dir():
    print(p); sys.exit(0)
sys.exit("pinocchio is not installed from the cmeel wheel `pin` (no cmeel.prefix)")
EOF
)" || die "cannot locate cmeel.prefix in $venv"
inc="$prefix/include"
lib="$prefix/lib"
[[ -f "$inc/pinocchio/parsers/urdf.hpp" ]] || die "no Pinocchio headers under $inc"
[[ -f "$lib/libpinocchio_parsers.so" && -f "$lib/libpinocchio_default.so" ]] \
  || die "no libpinocchio_parsers.so / libpinocchio_default.so under $lib"

# Header-only dependencies that the pin wheel does not ship (cmeel-eigen and
# cmeel-urdfdom-headers are only build dependencies of it): take them from the system or from
# $EIGEN3_INCLUDE_DIR / $URDFDOM_HEADERS_INCLUDE_DIR, else pip-install them with --target into
# target/pinocchio-bench/deps (the venv is left untouched).
find_or_fetch() { # $1 file to find, $2 pip requirement, $3 include subdir in the wheel, rest: dirs
  local file="$1" req="$2" sub="$3" d; shift 3
  for d in "$@"; do
    if [[ -n "$d" && -f "$d/$file" ]]; then echo "$d"; return 0; fi
  done
  local name="${req%%[<>=]*}"
  d="$out/deps/$name/cmeel.prefix/include/$sub"
  if [[ ! -f "$d/$file" ]]; then
    log "no $file found: pip install --target $out/deps/$name '$req'"
    rm -rf "$out/deps/$name"
    "$py" -m pip install --quiet --no-deps --target "$out/deps/$name" "$req" >&2 \
      || die "pip install '$req' failed"
    [[ -f "$d/$file" ]] || die "'$req' installed no $d/$file"
  fi
  echo "$d"
}
mkdir -p "$out"
eigen="$(find_or_fetch Eigen/Core "cmeel-eigen>=3.4.1,<3.5" eigen3 \
  "${EIGEN3_INCLUDE_DIR:-}" "$inc/eigen3" /usr/include/eigen3 /usr/local/include/eigen3)"
urdfh="$(find_or_fetch urdf_model/model.h "cmeel-urdfdom-headers>=3,<4" urdfdom_headers \
  "${URDFDOM_HEADERS_INCLUDE_DIR:-}" "$inc/urdfdom_headers" "$inc" /usr/include /usr/local/include)"

# The flags of Pinocchio's own benchmarks (-O3 -march=native), plus:
#  - the compile definitions of the wheel's CMake targets (pinocchio_headers, pinocchio_parsers):
#    Boost.MPL/Fusion limits and the urdfdom switches;
#  - EIGEN_MAX_ALIGN_BYTES=16 EIGEN_MALLOC_ALREADY_ALIGNED=1: the wheel's libraries are built for
#    generic x86-64 (SSE2: 16-byte Eigen alignment, plain malloc/free). Model objects cross into
#    them (urdf::buildModel fills the Model in libpinocchio_parsers; Data too in the lib variant).
#    Under -march=native (AVX) Eigen would otherwise use 32-byte alignment and its "handmade"
#    aligned allocator, and free()ing the library's plain-malloc'ed vectors crashes (seen:
#    SIGSEGV in ~ModelTpl right after buildModel). The code is still AVX2/FMA; only the
#    alignment assumption (unaligned 32-byte loads) is the library's.
flags=(-O3 -march=native -DNDEBUG -std=c++17)
defs=(
  -DEIGEN_MAX_ALIGN_BYTES=16 -DEIGEN_MALLOC_ALREADY_ALIGNED=1
  -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30
  -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12
  -DPINOCCHIO_WITH_URDFDOM -DPINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION=3
  -DPINOCCHIO_URDFDOM_HEADERS_MINOR_VERSION=0 -DPINOCCHIO_URDFDOM_HEADERS_PATCH_VERSION=0
  "-DSAT7_URDF=\"$root/examples/models/sat7.urdf\"" "-DSTATES_DIR=\"$out\""
)
incs=(-isystem "$inc" -isystem "$inc/pinocchio/deprecated" -isystem "$eigen" -isystem "$urdfh")
# libpinocchio_parsers: urdf::details::parseRootTree (the URDF reader); libpinocchio_default: the
# explicit instantiations (Model, Data, algorithms in the lib variant). Their own dependencies
# (libpinocchio_collision, libcoal, liburdfdom_*, libboost_*) come through their RUNPATH $ORIGIN.
libs=(-L"$lib" -Wl,-rpath,"$lib" -Wl,--as-needed -lpinocchio_parsers -lpinocchio_default)
extra=()
[[ -n "${PIN_BENCH_EXTRA_CXXFLAGS:-}" ]] && read -r -a extra <<<"$PIN_BENCH_EXTRA_CXXFLAGS"

mkdir -p "$out"
build() { # $1 output name, rest: extra flags
  local name="$1"; shift
  log "compiling $out/$name (pin $have_version, $prefix)"
  log "  $cxx ${flags[*]} $* ${extra[*]:-} ${defs[*]} ${incs[*]} $here/bench.cpp -o $out/$name ${libs[*]}"
  "$cxx" "${flags[@]}" "$@" ${extra[@]+"${extra[@]}"} "${defs[@]}" "${incs[@]}" \
    "$here/bench.cpp" -o "$out/$name.tmp" "${libs[@]}" || die "compiling $name failed"
  mv "$out/$name.tmp" "$out/$name"
}
case "$variant" in
  header) build bench ;;
  lib) build bench-lib -DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION ;;
  both) build bench; build bench-lib -DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION ;;
esac
log "done"
