#!/usr/bin/env bash
# Renders every Khronos sample model in ../shared/gltf-samples under an environment map and
# writes docs/gltf-samples.md: each render beside the Khronos screenshot from the model's
# folder, with its licence, its render time and the notes in docs/gltf-samples-notes.md.
#
#   docs/gltf-samples.sh                 # 256², 64 spp of BPT under studio.exr
#   SPP=16 SIZE=128 docs/gltf-samples.sh # a quicker look
#
# Needs ../shared (the developers' data); users can point SAMPLES and ENVIRONMENT elsewhere.
set -euo pipefail
cd "$(dirname "$0")/.."
SAMPLES=${SAMPLES:-../shared/gltf-samples}
ENVIRONMENT=${ENVIRONMENT:-../shared/environments/studio.exr}
SPP=${SPP:-64}
SIZE=${SIZE:-256}
ALGO=${ALGO:-bpt}
OUT=docs/gltf-samples
PAGE=docs/gltf-samples.md
NOTES=docs/gltf-samples-notes.md

cargo build --release --quiet
mkdir -p "$OUT"
{
    echo "# Khronos sample models"
    echo
    echo "Every model in \`../shared/gltf-samples\` rendered by bidir ($ALGO, ${SIZE}², $SPP spp,"
    echo "max depth 8) under \`$(basename "$ENVIRONMENT")\`, beside the screenshot that ships with the"
    echo "model (a rasterising viewer with image-based lighting, so lighting and framing differ by"
    echo "design). bidir has no camera of its own for these files: it frames the bounds from +Z."
    echo "Made by \`docs/gltf-samples.sh\`; rerun it to regenerate this page and the images."
    echo
    cat "$NOTES"
    echo
    echo "| model | bidir | Khronos screenshot | render | licence |"
    echo "|---|---|---|---|---|"
} > "$PAGE"

for dir in "$SAMPLES"/*/; do
    name=$(basename "$dir")
    gltf=$(find "$dir/glTF" -maxdepth 1 -name '*.gltf' | sort | head -n 1)
    [ -n "$gltf" ] || continue
    start=$(date +%s%N)
    ./target/release/bidir render "$gltf" --environment "$ENVIRONMENT" --algo "$ALGO" \
        --width "$SIZE" --height "$SIZE" --spp "$SPP" --quiet \
        -o "$OUT/$name.png" --stats "$OUT/$name.json"
    ms=$((($(date +%s%N) - start) / 1000000))
    seconds="$((ms / 1000)).$((ms % 1000 / 100))"
    shot=$(find "$dir/screenshot" -maxdepth 1 -name 'screenshot.*' | sort | head -n 1)
    ext=${shot##*.}
    cp "$shot" "$OUT/$name-khronos.$ext"
    chmod u+w "$OUT/$name-khronos.$ext"
    licence=$(grep -o -E 'CC0|CC-BY 4.0|Creative Commons Attribution 4.0' "$dir/README.md" | head -n 1 |
        sed 's/Creative Commons Attribution 4.0/CC-BY 4.0/')
    licence=${licence:-"see the model's README"}
    nonfinite=$(grep -o '"non_finite_samples": *[0-9]*' "$OUT/$name.json" | grep -o '[0-9]*$' || echo "?")
    printf '| %s | ![%s](gltf-samples/%s.png) | ![Khronos](gltf-samples/%s-khronos.%s) | %s s, %s non-finite | %s |\n' \
        "$name" "$name" "$name" "$name" "$ext" "$seconds" "$nonfinite" "$licence" >> "$PAGE"
    echo "$name: $seconds s" >&2
done
