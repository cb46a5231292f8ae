#!/usr/bin/env bash
# Regenerates docs/sampler.md: what the sobol sampler gains over independent samples.
#   1. Equal spp on cornell_spheres (256²): PT 64 spp and BPT 16 spp against the Mitsuba
#      reference, and direct light alone (PT, max depth 2) as the spread of two seeds, three
#      seeds each, sobol and independent interleaved.
#   2. `bidir converge --samplers sobol,independent`: equal time, with the relMSE-vs-spp slope.
#   3. An environment-lit real asset (MetalRoughSpheresNoTextures under studio.exr, 256²)
#      at equal time against a long bidir reference; with BASE_BIN (a bidir binary of the
#      commit before the sampler and the compensated environment distribution) also that
#      commit's error, side by side.
#   4. Samples per second, interleaved: sobol, independent and BASE_BIN when given.
#   5. Seed independence: the default render's two seeds against each other, per sampler.
#
#   bash docs/sampler.sh                         # about 20 minutes on 2 cores
#   BASE_BIN=/path/to/old/bidir bash docs/sampler.sh
#
# Nothing else should run meanwhile: the timings of 2-4 are the point. Needs ../shared for 3
# (the developers' data; SAMPLES and ENVIRONMENT point elsewhere).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
bin=target/release/bidir
SAMPLES=${SAMPLES:-../shared/gltf-samples}
ENVIRONMENT=${ENVIRONMENT:-../shared/environments/studio.exr}
TIME=${TIME:-30}
REF_TIME=${REF_TIME:-600}
out=docs/results/sampler
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$out"
page=docs/sampler.md
box=assets/cornell_spheres
asset="$SAMPLES/MetalRoughSpheresNoTextures/glTF/MetalRoughSpheresNoTextures.gltf"
[ -f "$asset" ] || asset=$(find "$SAMPLES/MetalRoughSpheresNoTextures" -name '*.gltf' | head -1)

rel_mse() { # test reference [compare arguments]
    "$bin" compare "$@" --json | sed -n 's/.*"rel_mse": \([0-9.e-]*\).*/\1/p'
}
sps() { sed -n 's/.*"samples_per_second": \([0-9.e+-]*\).*/\1/p' "$1" | head -1; }
ratio() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.2f", a / b }'; }
mean() { awk '{ s += $1 } END { printf "%.5f", s / NR }'; }

{
echo "# The sobol sampler against independent samples"
echo
echo "Made by \`bash docs/sampler.sh\`${BASE_BIN:+ with \`BASE_BIN\` the commit before}, on $(date -u +%Y-%m-%d);"
echo "$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), family $(grep -m1 'cpu family' /proc/cpuinfo | cut -d: -f2 | xargs), $(nproc) cores."
echo "Lower is better everywhere but in samples/s. \`shaders/rng.wgsl\` has the sampler and its"
echo "dimension layout."
echo
echo "## 1. Equal samples, cornell_spheres (256²)"
echo
echo "relMSE against \`$box/reference.exr\` (Mitsuba 3, 10240 spp) per seed; for direct light"
echo "alone (max depth 2, no reference) the relMSE between seeds 1 and 2, which is twice a"
echo "render's own."
echo
echo "| case | seed | sobol | independent | independent / sobol |"
echo "|---|---|---|---|---|"
} > "$page"

for case in "pt 64 8" "bpt 16 8"; do
    set -- $case
    for seed in 1 2 3; do
        for s in sobol independent; do
            "$bin" render "$box/scene.gltf" --algo "$1" --spp "$2" --max-depth "$3" --width 256 \
                --height 256 --seed "$seed" --sampler "$s" -o "$tmp/$s.exr" --quiet
            eval "e_$s=$(rel_mse "$tmp/$s.exr" "$box/reference.exr")"
        done
        echo "| ${1^^} $2 spp, depth $3 | $seed | $e_sobol | $e_independent | $(ratio "$e_independent" "$e_sobol") |" >> "$page"
    done
done
for s in sobol independent; do
    for seed in 1 2; do
        "$bin" render "$box/scene.gltf" --algo pt --spp 64 --max-depth 2 --width 256 --height 256 \
            --seed "$seed" --sampler "$s" -o "$tmp/${s}_$seed.exr" --quiet
    done
    eval "e_$s=$(rel_mse "$tmp/${s}_1.exr" "$tmp/${s}_2.exr")"
done
echo "| PT 64 spp, depth 2 (direct light) | 1 vs 2 | $e_sobol | $e_independent | $(ratio "$e_independent" "$e_sobol") |" >> "$page"

{
echo
echo "## 2. Equal time, cornell_spheres (\`bidir converge\`, $TIME s each)"
echo
} >> "$page"
"$bin" converge "$box/scene.gltf" --reference "$box/reference.exr" --algos pt,bpt \
    --samplers sobol,independent --time "$TIME" --width 256 --height 256 --out "$out/cornell_spheres" \
    > /dev/null
rm -f "$out"/cornell_spheres/*.exr
sed -n '/^| algorithm/,/^$/p' "$out/cornell_spheres/report.md" >> "$page"
echo "![error against time](results/sampler/cornell_spheres/error.png)" >> "$page"

{
echo
echo "## 3. An environment-lit asset: MetalRoughSpheresNoTextures under studio.exr (256²)"
echo
echo "Equal time ($TIME s each) against a bidir reference: PT, sobol, $REF_TIME s in two seeds."
echo "This tree's error is the sampler and the compensated environment distribution together;"
echo "its independent sampler alone isolates the compensation."
echo
echo "| algorithm | build | sampler | spp | relMSE | relMSE / this tree's sobol |"
echo "|---|---|---|---|---|---|"
} >> "$page"
ref="$tmp/env_ref.exr"
half=$(awk -v t="$REF_TIME" 'BEGIN { print t / 2 }')
"$bin" render "$asset" --environment "$ENVIRONMENT" --algo pt --time "$half" --width 256 --height 256 \
    --seed 101 -o "$tmp/ref_a.exr" --quiet
"$bin" render "$asset" --environment "$ENVIRONMENT" --algo pt --time "$half" --width 256 --height 256 \
    --seed 102 -o "$tmp/ref_b.exr" --quiet
"$bin" merge "$tmp/ref_a.exr" "$tmp/ref_b.exr" -o "$ref" > /dev/null
for algo in pt bpt; do
    runs=("this sobol $bin --sampler sobol" "this independent $bin --sampler independent")
    [ -n "${BASE_BIN:-}" ] && runs+=("before independent $BASE_BIN")
    best=""
    for run in "${runs[@]}"; do
        set -- $run
        build=$1; sampler=$2; exe=$3; shift 3
        "$exe" render "$@" "$asset" --environment "$ENVIRONMENT" --algo "$algo" --time "$TIME" --width 256 \
            --height 256 --seed 7 -o "$tmp/env.exr" --stats "$tmp/env.json" --quiet
        e=$(rel_mse "$tmp/env.exr" "$ref")
        spp=$(sed -n 's/.*"spp": \([0-9]*\).*/\1/p' "$tmp/env.json" | head -1)
        [ -z "$best" ] && best=$e
        echo "| ${algo^^} | $build | $sampler | $spp | $e | $(ratio "$e" "$best") |" >> "$page"
    done
done

{
echo
echo "## 4. Samples per second, interleaved (cornell_spheres, 256², three rounds)"
echo
echo "| algorithm | round | sobol | independent |${BASE_BIN:+ before |}"
echo "|---|---|---|---|${BASE_BIN:+---|}"
} >> "$page"
for algo in pt bpt; do
    for round in 1 2 3; do
        row="| ${algo^^} | $round"
        for run in "$bin --sampler sobol" "$bin --sampler independent" ${BASE_BIN:+"$BASE_BIN"}; do
            set -- $run
            exe=$1; shift
            "$exe" render "$@" "$box/scene.gltf" --algo "$algo" --spp 16 --width 256 --height 256 \
                -o "$tmp/s.exr" --stats "$tmp/s.json" --quiet
            row="$row | $(awk -v v="$(sps "$tmp/s.json")" 'BEGIN { printf "%.3f M", v / 1e6 }')"
        done
        echo "$row |" >> "$page"
    done
done
{
echo
echo "## 5. Seed independence: the default render (BPT, 512², ${SEED_SPP:-32} spp), two seeds"
echo
echo "The relMSE of seed 1 against seed 2 estimates twice a render's own error only where the"
echo "seeds are independent: a sampler whose seeds converged to each other (as sobol's BPT did"
echo "while the connections' roulette drew from it) shows a far smaller figure than independent"
echo "samples do. Comparable figures are what independence looks like."
echo
echo "| sampler | relMSE seed 1 vs seed 2 |"
echo "|---|---|"
} >> "$page"
for s in sobol independent; do
    for seed in 1 2; do
        "$bin" render --spp "${SEED_SPP:-32}" --seed "$seed" --sampler "$s" -o "$tmp/seed_$seed.exr" --quiet
    done
    echo "| $s | $(rel_mse "$tmp/seed_1.exr" "$tmp/seed_2.exr") |" >> "$page"
done
echo >> "$page"
echo "wrote $page"
