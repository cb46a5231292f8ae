#!/usr/bin/env bash
# Cost against size (issue 15): time per sample of PT and BPT at 256², depth 8, on the Cornell
# box whose two spheres are icospheres of subdivision levels 2 to 9 (about 650 to 10.5 M
# triangles; docs/size_sweep.py writes them), and the BVH build time and the process's peak
# resident memory at each size. From level 9 on lavapipe, the BVH and the triangles take
# several storage bindings each (src/gpu/binding_parts.rs).
#
#   bash docs/size_sweep.sh [SPP] [LEVELS…]      # default: 16 spp, levels 2 3 4 5 6 7 8 9
#
# Writes docs/results/size-sweep.md. Needs python3, GNU time (/usr/bin/time) and a release
# build. The renders run one after another on this machine, so their ratios are side by side
# in one run. Level 9 takes about 4 minutes to write and 3.5 GB of memory to render.
set -euo pipefail
cd "$(dirname "$0")/.."
spp=${1:-16}
shift || true
levels=${*:-2 3 4 5 6 7 8 9}
bin=${BIDIR:-target/release/bidir}
[ -x "$bin" ] || cargo build --release
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
out=docs/results/size-sweep.md
rows=()
for level in $levels; do
    python3 docs/size_sweep.py "$level" "$work/l$level" > /dev/null
    for algo in pt bpt; do
        /usr/bin/time -f %M -o "$work/l$level-$algo.rss" \
        "$bin" render "$work/l$level/scene.gltf" --algo "$algo" --width 256 --height 256 \
            --max-depth 8 --spp "$spp" --quiet -o "$work/l$level-$algo.exr" \
            --stats "$work/l$level-$algo.json" 2> "$work/l$level-$algo.log" || {
            echo "level $level $algo failed:"; tail -3 "$work/l$level-$algo.log"; continue; }
        rows+=("$(python3 -c '
import json, sys
s = json.load(open(sys.argv[1]))
print(sys.argv[2], sys.argv[3], s["setup"]["triangles"], s["samples_per_second"], s["setup"]["bvh_build_seconds"], open(sys.argv[4]).read().split()[-1])
' "$work/l$level-$algo.json" "$level" "$algo" "$work/l$level-$algo.rss")")
        echo "${rows[-1]}"
    done
done
printf '%s\n' "${rows[@]}" | python3 -c '
import sys
rows = [l.split() for l in sys.stdin if l.strip()]
base = {}
for level, algo, tris, sps, build, rss in rows:
    base.setdefault(algo, float(sps))
print("# Cost against size\n")
print("Made by `bash docs/size_sweep.sh %s` on this machine (lavapipe, 2 cores): the Cornell box of" % sys.argv[1])
print("`assets/cornell_spheres` with its spheres tessellated at each icosphere level, 256², depth 8.")
print("Time per sample is relative to the smallest scene of the same algorithm.\n")
print("| level | triangles | algorithm | M samples/s | time per sample vs smallest | BVH build | peak RSS |")
print("|---|---|---|---|---|---|---|")
for level, algo, tris, sps, build, rss in rows:
    print("| %s | %s | %s | %.3f | %.2f× | %.0f ms | %.0f MB |" % (level, f"{int(tris):,}", algo.upper(),
          float(sps) * 1e-6, base[algo] / float(sps), float(build) * 1e3, int(rss) / 1e3))
' "$spp" > "$out"
cat "$out"
