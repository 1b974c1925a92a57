#!/usr/bin/env bash
# Issue 16's large-platform figures, each one run of the real binary:
#   bench/large_runs.sh plate    [BUILD]  the generated 24 x 20 x 0.5 in plate with 40 holes
#                                         (make-demo --bench-plate) at 0.002 in,
#                                         --memory-budget 8; LAYERS=1 adds SLC layers every
#                                         0.004 in (their field is held whole: about 13.8
#                                         GiB, refused under 8)
#   bench/large_runs.sh platform [BUILD]  bench/platform_shared12.json: 12 shared parts at
#                                         0.002 in on viper-pro-like, --memory-budget 8
# Prints wall time, peak RSS (GNU time), the estimate and the tiles (from the report).
# The outputs are large (the plate's STL is about 25 GB); they go to $BENCH_OUT (default a
# temporary folder) and are removed afterwards unless KEEP=1.
set -euo pipefail
what=${1:?usage: large_runs.sh plate|platform [BUILD]}
here=$(cd "$(dirname "$0")" && pwd)
bin=$(realpath "${2:-$here/../build}")/vdb_nuoffset
budget=${BUDGET:-8}
[ -x "$bin" ] || { echo "large_runs.sh: $bin: not built" >&2; exit 2; }
[ -x /usr/bin/time ] || { echo "large_runs.sh: needs GNU time (apt-get install time)" >&2; exit 2; }
out=${BENCH_OUT:-$(mktemp -d)}
mkdir -p "$out"
[ "${KEEP:-0}" = 1 ] || trap 'rm -rf "$out"' EXIT

case "$what" in
plate)
  "$bin" -q make-demo "$out" --bench-plate
  cmd=("$bin" --memory-budget "$budget" compensate "$out/plate_24x20in_40holes.stl" --at 0,0
       --voxel 0.002 -o "$out/plate.stl" --report "$out/report.json")
  [ "${LAYERS:-0}" = 1 ] && cmd+=(--layers "$out/plate.slc" --layer-thickness 0.004)
  report=$out/report.json ;;
platform)
  [ -d "$here/../../shared/models/parts" ] || { echo "large_runs.sh: ../shared/models is absent" >&2; exit 2; }
  cmd=("$bin" --memory-budget "$budget" job "$here/platform_shared12.json" -o "$out/platform")
  report=$out/platform/job_report.json ;;
*) echo "large_runs.sh: unknown run '$what' (plate or platform)" >&2; exit 2 ;;
esac

/usr/bin/time -v -o "$out/time.txt" "${cmd[@]}" 2> >(grep -v '^ *[a-z_]* *[0-9.]*% ' >&2 || true)
python3 - "$out/time.txt" "$report" "$what" <<'PY'
import json, re, sys
t = open(sys.argv[1]).read()
wall = t.split("Elapsed (wall clock) time (h:mm:ss or m:ss): ")[1].split("\n")[0]
rss = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", t).group(1)) * 1024
r = json.load(open(sys.argv[2]))
print(f"{sys.argv[3]}: wall {wall}, peak RSS {rss / 2**30:.2f} GiB")
parts = r.get("parts", [r])
for p in parts:
    mem = p.get("memory_bytes", {})
    tiles = (p.get("resolution") or {}).get("tiles")
    o = p.get("output") or {}
    written = (o.get("mesh_defects") or {}).get("written") or {}
    bad = sum(v for k, v in written.items() if k != "self_intersections")
    print(f"  {p.get('name', p.get('input', {}).get('file', ''))}: "
          f"estimate {mem.get('estimated_peak', 0) / 2**30:.2f} GiB, "
          f"tiles {tiles['count'] if tiles else 'none (whole part)'}, "
          f"triangles {o.get('triangles')}, defects {bad} "
          f"(+{written.get('self_intersections', 0)} self-intersecting pairs), "
          f"volume {o.get('volume')}, {p.get('total_seconds', 0):.1f} s")
if "parts" in r:
    m = r.get("memory_bytes", {})
    print(f"  job: estimate {m.get('max_estimated_concurrent', 0) / 2**30:.2f} GiB at once, "
          f"{r.get('max_concurrent_parts')} parts at a time, {r.get('total_seconds', 0):.1f} s")
PY
