#!/usr/bin/env bash
# Regenerates docs/results.md: `bidir converge` on each scene in assets/ at 256², max depth 8,
# 60 s per algorithm, against the scene's independent reference. Run from the repository root:
#   bash docs/make_results.sh
# It takes about 8 minutes on a 2-core machine with lavapipe. Nothing else should run meanwhile:
# the timings are the point. With MITSUBA_PYTHON set (README, bench-rays), the ray-query
# section measures Mitsuba 3 side by side on the same rays (a minute more).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
bin=target/release/bidir
out=docs/results
# Only what this script writes: docs/results also holds the size sweep's, the soak test's
# and the BVH builders' tables, which their own scripts make.
rm -rf "$out"/cornell_spheres "$out"/cornell_point_glass "$out"/kernels_* "$out"/compile_times.md \
  "$out"/bench_rays.json
mkdir -p "$out"

run() { # scene, extra arguments
  local scene=$1; shift
  "$bin" converge "assets/$scene/scene.gltf" --reference "assets/$scene/reference.exr" \
    --algos pt,lt,bpt --time "${RESULTS_TIME:-60}" --width 256 --height 256 --max-depth 8 \
    --out "$out/$scene" "$@"
}
run cornell_spheres
# The point-light reference is a lower bound where mirror or glass is seen directly.
run cornell_point_glass --mask assets/cornell_point_glass/mask_specular.png --invert-mask
# Kernels specialised to each scene against the full ones, side by side in one run each.
# Driver caches stay as a user has them: with Mesa's shader cache switched off, lavapipe's
# full kernels ran 2.5x slower (trace_eye_subpaths 725-787 ms against 272-326 ms cached, same
# binary), which would credit specialisation with a driver effect.
for scene in cornell_spheres cornell_point_glass; do
  "$bin" converge "assets/$scene/scene.gltf" --reference "assets/$scene/reference.exr" \
    --algos pt,bpt --compare-full-kernels --time "${KERNELS_TIME:-30}" --width 256 --height 256 \
    --max-depth 8 --out "$out/kernels_$scene"
done
# Compile times, with Mesa's and bidir's shader caches off so that they are real compiles.
compile_seconds() { # scene, features
  MESA_SHADER_CACHE_DISABLE=true BIDIR_PIPELINE_CACHE=off "$bin" render "assets/$1/scene.gltf" \
    --features "$2" --width 16 --height 16 --spp 1 -o "$out/compile.png" --stats "$out/compile.json" --quiet
  sed -n 's/.*"shader_compile_seconds": \([0-9.]*\).*/\1/p' "$out/compile.json" | head -1
}
: > "$out/compile_times.md"
for scene in cornell_spheres cornell_point_glass; do
  printf '| %s | %.2f s | %.2f s |\n' "$scene" "$(compile_seconds $scene scene)" "$(compile_seconds $scene full)" \
    >> "$out/compile_times.md"
done
rm -f "$out/compile.png" "$out/compile.json"
# The per-algorithm EXRs are large and the PNGs show them; keep the repository small.
rm -f "$out"/*/*.exr "$out/compile_times.md.tmp"

# Ray queries alone (bidir bench-rays), against Mitsuba 3's. With MITSUBA_PYTHON (a Python
# with mitsuba and numpy, README "bench-rays"), the two replay the same rays side by side
# (docs/bench_against_mitsuba.sh); without it, bidir's figures stand against those issue 14
# measured for Mitsuba on this machine on another day.
"$bin" bench-rays assets/cornell_spheres/scene.gltf --runs 5 --json "$out/bench_rays.json" > /dev/null
bench_rays_table() {
  if [ -n "${MITSUBA_PYTHON:-}" ]; then
    echo "\`MITSUBA_PYTHON=... docs/bench_against_mitsuba.sh\`: bidir bench-rays and Mitsuba 3's"
    echo "\`ray_intersect_preliminary\` (closest) and \`ray_test\` (any hit) on the same rays"
    echo "(\`--save-rays\`, replayed by \`docs/mitsuba_rays.py\`) and the same mesh, taking turns."
    echo
    docs/bench_against_mitsuba.sh
    return
  fi
  echo "\`bidir bench-rays assets/cornell_spheres/scene.gltf --runs 5\`. Mitsuba's figures are its"
  echo "\`ray_intersect_preliminary\` (closest) and \`ray_test\` (any hit) on the same mesh, machine"
  echo "and ray kinds, from issue 14 (Mitsuba 3.9.1, \`llvm_ad_rgb\`), not measured beside these:"
  echo "set MITSUBA_PYTHON to measure them side by side."
  echo
  python3 - "$out/bench_rays.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
# Mitsuba 3.9.1 (llvm_ad_rgb) on this 2-core machine and mesh, batches of 1 M rays (issue 14).
mitsuba = {"primary": (23.6, 68.8), "diffuse": (12.2, 27.5)}
print("| rays | bidir closest | bidir any hit | Mitsuba closest | Mitsuba any hit | closest: Mitsuba / bidir | any hit: Mitsuba / bidir |")
print("|---|---|---|---|---|---|---|")
for s in d["sets"]:
    c, a = s["closest"]["rays_per_second"] / 1e6, s["any_hit"]["rays_per_second"] / 1e6
    m = mitsuba.get(s["name"])
    if m:
        print(f"| {s['name']} | {c:.2f} M/s | {a:.2f} M/s | {m[0]} M/s | {m[1]} M/s | {m[0] / c:.1f}× | {m[1] / a:.1f}× |")
    else:
        print(f"| {s['name']} | {c:.2f} M/s | {a:.2f} M/s | | | | |")
print()
print(f"{d['adapter']}, {d['triangles']} triangles, best of {d['runs']} runs; "
      f"{d['check_sample']} rays of each set checked against the CPU BVH: "
      f"{'no difference' if d['check_passed'] else 'DIFFERENCES (see the JSON)'}.")
PY
}

samples_per_second() { # scene, algorithm (upper case): the samples/s column of its report row
  awk -F'|' -v a=" $2 " '$2 == a { gsub(/ /, "", $4); print $4 }' "$out/$1/report.md"
}

{
  echo "# Results: speed against error"
  echo
  echo "Made by \`bash docs/make_results.sh\` on $(date -u +%Y-%m-%d). Each section is the"
  echo "\`report.md\` that \`bidir converge\` wrote into \`docs/results/<scene>/\`, beside its CSV, plot"
  echo "and crops."
  echo
  for scene in cornell_spheres cornell_point_glass; do
    sed -e "s|^# Convergence: .*|## $scene|" \
        -e "s|(error.png)|(results/$scene/error.png)|" \
        -e "s|(crops.png)|(results/$scene/crops.png)|" "$out/$scene/report.md"
    echo
  done
  echo "## Why some slopes are flatter than −½"
  echo
  echo "A slope flatter than −½ means the error stops falling: bias, or an accumulation floor."
  echo "Both flat curves here are bias that the technique cannot avoid, not a defect:"
  echo "- LT on cornell_spheres: light tracing through a pinhole never sees the mirror and glass"
  echo "  spheres (they stay black), so its error converges to that missing part (mean ratio ≈ 0.9)."
  echo "- PT on cornell_point_glass: path tracing cannot sample point light → glass → diffuse → eye,"
  echo "  so its diffuse pixels converge to about 4.5% too dark, as Mitsuba's path tracer does."
  echo
  echo "## Kernels specialised to the scene against the full ones"
  echo
  echo "Each scene's kernels are compiled for the BSDF and light kinds it contains: WGSL override"
  echo "constants guard every case of the BSDF and light switches (\`src/render/features.rs\`), and"
  echo "the strategy-image code is left out unless \`--strategies\` asks for it. \`-FULL\` rows use"
  echo "the unspecialised kernels (\`--features full\`). Both ran in one"
  echo "\`bidir converge --compare-full-kernels\` per scene: 256², max depth 8, ${KERNELS_TIME:-30} s each."
  echo "The compile column there comes from Mesa's shader cache. The real compile times, with the"
  echo "caches off (shader creation plus the first dispatch, where lavapipe compiles):"
  echo
  echo "| scene | specialised | full |"
  echo "|---|---|---|"
  cat "$out/compile_times.md"
  echo
  for scene in cornell_spheres cornell_point_glass; do
    echo "### $scene"
    echo
    grep '^|' "$out/kernels_$scene/report.md"
    echo
  done
  if [ -f docs/results/size-sweep.md ]; then
    # The sweep takes a while and has its own script: its last table is included as it is.
    echo "## Cost against size"
    echo
    echo "From \`docs/results/size-sweep.md\`, which \`bash docs/size_sweep.sh 32\` wrote:"
    echo
    sed -n '2,$p' docs/results/size-sweep.md
    echo
  fi
  echo "## Ray queries alone, against Mitsuba 3"
  echo
  echo "1 M primary camera rays, the diffuse bounces from their hits (incoherent) and shadow rays"
  echo "from those hits to the lights, made once on the CPU, each query alone in its kernel."
  echo
  bench_rays_table
  echo
  echo "## Against other renderers on this machine"
  echo
  echo "cornell_spheres, 256², max depth 8, pixel samples per second. The other renderers' figures"
  echo "are those DESIGN.md records for this 2-core machine (CPU renderers, measured by the project"
  echo "before this repository existed); bidir's are from the table above, on lavapipe (Mesa's software"
  echo "Vulkan on the same 2 cores)."
  echo
  echo "| renderer | algorithm | device | samples/s |"
  echo "|---|---|---|---|"
  echo "| Mitsuba 3 (llvm) | path | CPU, 2 cores | about 2.7 M |"
  echo "| LuxCore | PATHCPU | CPU, 2 cores | about 0.6 M |"
  echo "| LuxCore | BIDIRCPU | CPU, 2 cores | about 0.24 M |"
  echo "| bidir | PT | lavapipe, 2 cores | $(samples_per_second cornell_spheres PT) |"
  echo "| bidir | LT | lavapipe, 2 cores | $(samples_per_second cornell_spheres LT) |"
  echo "| bidir | BPT | lavapipe, 2 cores | $(samples_per_second cornell_spheres BPT) |"
  echo
  echo "Mitsuba's path tracer at 256 spp reaches relMSE 0.01426 on cornell_spheres in 7.2 s"
  echo "(../shared/scenes/README.md). bidir's estimators match Mitsuba's error per sample (README);"
  echo "its samples per second on a software rasteriser's compute path are the gap."
} > docs/results.md
echo "wrote docs/results.md"
