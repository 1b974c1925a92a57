#!/usr/bin/env bash
# Refactor guard: build the CLI of a previous commit and compare the bytes of what both
# builds write (STL, .vdb, CLI/SLC layer files, SVG, PNG; reports with their timing and
# memory fields removed; stdout with the same removed) on the demo parts, the box and sphere
# and, when ../shared/models is present, the shared real parts at 0.004 in.
#
# Usage: tools/scripts/compare_outputs.sh [REV] [--quick]
#   REV      the commit to compare against (default HEAD~1 when the work tree is clean, else
#            HEAD): it is checked out in a git worktree under build-compare/ and only its
#            vdb_nuoffset target is built (cached per commit).
#   --quick  demo parts only (about a minute); the default also runs the shared parts.
# The current build is build/vdb_nuoffset (built first). Exit 0 when every output is
# identical, 1 with the list of files that differ.
set -euo pipefail
cd "$(dirname "$0")/../.."
ROOT=$PWD
REV=""
QUICK=0
for a in "$@"; do
  case "$a" in
    --quick) QUICK=1 ;;
    *) REV="$a" ;;
  esac
done
if [ -z "$REV" ]; then
  if git diff --quiet HEAD -- && git diff --cached --quiet; then REV=HEAD~1; else REV=HEAD; fi
fi
SHA=$(git rev-parse --verify "$REV^{commit}")
BASE_SRC="$ROOT/build-compare/src-$SHA"
BASE_BUILD="$ROOT/build-compare/build-$SHA"
if [ ! -x "$BASE_BUILD/vdb_nuoffset" ]; then
  [ -d "$BASE_SRC" ] || git worktree add --detach "$BASE_SRC" "$SHA" >/dev/null
  cmake -S "$BASE_SRC" -B "$BASE_BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release \
    -DNUOFFSET_BUILD_TESTS=OFF -DNUOFFSET_BUILD_BENCH=OFF >/dev/null
  cmake --build "$BASE_BUILD" --target vdb_nuoffset -j"$(nproc)"
fi
cmake --build build --target vdb_nuoffset -j"$(nproc)"

OUT="$ROOT/build-compare/out"
rm -rf "$OUT"
mkdir -p "$OUT"
SHARED="$ROOT/../shared/models/parts"

# Each case: a name and the arguments after the binary; @O@ is the case's output folder.
CASES=()
add() { CASES+=("$1|$2"); }
D=assets/demo
add frame_corner "compensate $D/frame.stl --machine viper-pro-like --at 13,10.5 --voxel 0.004 -o @O@/tp.stl --vdb @O@/tp.vdb --report @O@/report.json --layers @O@/layers.cli --layer-thickness 0.004 --svg @O@/svg"
add cube_rotated "compensate $D/cube_1in.stl --at -12,9 --rotate 17 --voxel 0.004 -o @O@/tp.stl --vdb @O@/tp.vdb --layers @O@/layers.cli --layer-thickness 0.008 --cli-format binary"
add block_adaptive "compensate $D/cube_4x4x1in.stl --at 13,10.5 --voxel 0.008 --adaptivity 0.2 -o @O@/tp.stl --report @O@/report.json"
add cube_uniform "compensate $D/cube_1in.stl --at 5,-4 --voxel 0.004 --uniform -o @O@/tp.stl --vdb @O@/tp.vdb"
add cube_table "compensate $D/cube_1in.stl --machine viper-pro-like-table --at 9,7 --voxel 0.004 -o @O@/tp.stl"
add cube_refract "compensate $D/cube_1in.stl --at -9,-7 --voxel 0.004 --refraction-index 1.5 -o @O@/tp.stl"
add cube_tolerance "compensate $D/cube_1in.stl --machine viper-hr-like --at 3,3 --tolerance 0.003 -o @O@/tp.stl"
add block_mm "compensate $D/cube_4x4x1in.stl --units mm --at 2,2 --voxel 0.002 -o @O@/tp.stl --vdb @O@/tp.vdb"
# Tiled runs: the streamed STL and the layers sliced tile by tile (with the part's sections
# for the SVGs; hatched).
add frame_tiles "compensate $D/frame.stl --machine viper-pro-like --at 13,10.5 --voxel 0.004 --tile-size 0.25 -o @O@/tp.stl --vdb @O@/tp.vdb --report @O@/report.json --layers @O@/layers.slc --layer-thickness 0.004 --svg @O@/svg"
add cube_tiles_hatch "compensate $D/cube_1in.stl --at -12,9 --rotate 17 --voxel 0.004 --tile-size 0.3 -o @O@/tp.stl --layers @O@/layers.cli --layer-thickness 0.004 --hatch-spacing 0.01 --borders 1"
add demo_job "job assets/jobs/demo_platform.json -o @O@/job"
add demo_job_dry "job assets/jobs/demo_platform.json -o @O@/dry --dry-run"
add evaluate_cubes "evaluate $D/cube_1in.stl $D/cube_1in.stl --at 12,9 --at 0,0 --rotate 0,20 --voxel 0.004 --report @O@/eval.json --png @O@/eval.png --vdb @O@/eval.vdb"
add make_table "make-table -o @O@/table.csv --spacing 5"
add make_profiles "make-table -o @O@/profiles.csv --spacing 10 --profiles"
add bad_part "compensate ../shared/models/bad/cube_flipped_facets.stl -o @O@/x.stl --voxel 0.01"
add bad_flag "compensate $D/cube_1in.stl -o @O@/x.stl --voxel -1"
# Cases that read an earlier case's output (run after it, same folder layout).
add simulate_stl "simulate @B@/frame_corner/tp.stl -o @O@/pred.stl --vdb @O@/pred.vdb"
add simulate_vdb "simulate @B@/cube_rotated/tp.vdb -o @O@/pred.stl"
add simulate_layered "simulate @B@/cube_rotated/tp.vdb -o @O@/pred.stl --layered 0.008"
add slice_vdb "slice @B@/frame_corner/tp.vdb -o @O@/slice.cli --layer-thickness 0.004 --svg @O@/svg"
add sampled "compensate $D/cube_1in.stl --sampled-profiles @B@/make_profiles/profiles.csv --at 4,4 --voxel 0.004 -o @O@/tp.stl"
add sphere_corner "compensate @B@/sphere/sphere.stl --at 12,10 --voxel 0.004 -o @O@/tp.stl --vdb @O@/tp.vdb"

if [ "$QUICK" = 0 ] && [ -d "$SHARED" ]; then
  for f in "$SHARED"/*.stl; do
    n=$(basename "$f" .stl)
    case "$n" in
      spot|stanford_bunny_25k_closed|armadillo_100k|fandisk|rocker_arm|menger_sponge_level3) u=in ;;
      *) u=mm ;;
    esac
    add "shared_$n" "compensate $f --units $u --at 1,-1 --voxel 0.004 -o @O@/tp.stl --vdb @O@/tp.vdb --layers @O@/layers.cli --layer-thickness 0.004"
  done
fi

# A sphere of radius 0.5 (60 bands), written by python (an independent, fixed mesh).
make_sphere() {
  mkdir -p "$1"
  python3 - "$1/sphere.stl" <<'PY'
import math, struct, sys
n = 60; r = 0.5; tris = []
def p(i, j):
    if i == 0: return (0.0, 0.0, r)
    if i == n: return (0.0, 0.0, -r)
    t = math.pi * i / n; f = 2 * math.pi * (j % (2 * n)) / (2 * n)
    return (r * math.sin(t) * math.cos(f), r * math.sin(t) * math.sin(f), r * math.cos(t))
for i in range(n):
    for j in range(2 * n):
        a, b, c, d = p(i, j), p(i + 1, j), p(i + 1, j + 1), p(i, j + 1)
        if i > 0: tris.append((a, b, d))
        if i < n - 1: tris.append((b, c, d))
with open(sys.argv[1], 'wb') as fh:
    fh.write(b'\0' * 80 + struct.pack('<I', len(tris)))
    for t in tris:
        fh.write(struct.pack('<3f', 0, 0, 0))
        for v in t: fh.write(struct.pack('<3f', *v))
        fh.write(b'\0\0')
PY
}

# Drop fields that differ between runs by nature (timings, memory, dates) from JSON and text.
normalize() {
  python3 - "$1" <<'PY'
import json, re, sys
path = sys.argv[1]
VOLATILE = re.compile(r'(second|time|timing|elapsed|memory|rss|peak|date|bytes_estimated)', re.I)
def strip(o):
    if isinstance(o, dict):
        return {k: strip(v) for k, v in o.items() if not VOLATILE.search(k)}
    if isinstance(o, list):
        return [strip(v) for v in o]
    return o
if path.endswith('.cli'):
    data = open(path, 'rb').read()
    open(path, 'wb').write(re.sub(rb'\$\$DATE/\d+', b'$$DATE/#', data))
    sys.exit(0)
text = open(path, encoding='utf-8', errors='replace').read()
try:
    out = json.dumps(strip(json.loads(text)), indent=1, sort_keys=True)
except ValueError:
    out = re.sub(r'\d+(\.\d+)?\s*(s|ms|GiB|MiB|GB|MB)\b', '#', text)
    out = re.sub(r'\r[^\n]*', '', out)
open(path, 'w').write(out)
PY
}

run_all() {  # binary, output root
  local bin=$1 root=$2
  make_sphere "$root/sphere"
  for c in "${CASES[@]}"; do
    local name=${c%%|*} args=${c#*|}
    local o="$root/$name"
    mkdir -p "$o" "$o/svg"
    args=${args//@O@/$o}
    args=${args//@B@/$root}
    set +e
    # shellcheck disable=SC2086
    "$bin" --quiet $args >"$o/stdout.txt" 2>"$o/stderr.txt"
    echo "exit $?" >>"$o/stdout.txt"
    set -e
    sed -i "s#$root#ROOT#g" "$o/stdout.txt" "$o/stderr.txt"
    echo "  $name"
  done
  find "$root" -type f \( -name '*.json' -o -name '*.txt' -o -name '*.cli' \) | while read -r f; do
    normalize "$f"
  done
}

# Both builds run in the same folder (paths in metadata and messages are then the same).
echo "compare: baseline $SHA"
run_all "$BASE_BUILD/vdb_nuoffset" "$OUT/run"
mv "$OUT/run" "$OUT/base"
echo "compare: current build"
run_all "$ROOT/build/vdb_nuoffset" "$OUT/run"
mv "$OUT/run" "$OUT/new"

files=$( (cd "$OUT/base" && find . -type f; cd "$OUT/new" && find . -type f) | sort -u)
differ=0
count=0
for f in $files; do
  count=$((count + 1))
  if ! cmp -s "$OUT/base/$f" "$OUT/new/$f"; then
    echo "DIFFERS: $f"
    differ=$((differ + 1))
  fi
done
echo "compare: $count files, $differ differ (outputs in $OUT)"
[ "$differ" = 0 ]
