#!/bin/sh
# The glyph frame as the work grows: benches/scenes/glyphs-10k.toml with smaller goal
# spacings (and a 3840x2160 image for the largest), each through `dunetess bench` on
# both paths with its peak memory, then through the oracle alone (one frame) for the
# oracle's own peak memory, one CSV row per scene. Then the oracle alone with 1 and
# 2 rayon threads on glyphs-10k and surface-dunes, RUNS interleaved runs.
#
#   sh benches/glyph_scaling.sh target/release/dunetess /tmp/scaling.csv /tmp/threads.csv
set -eu
B=${1:?the dunetess binary}
OUT=${2:?the scaling CSV}
THREADS=${3:?the thread CSV}
RUNS=${RUNS:-5}
FRAMES=${FRAMES:-3}
DIR=$(mktemp -d)
trap 'rm -rf "$DIR"' EXIT
SRC=benches/scenes/glyphs-10k.toml

echo "goal_spacing,width,height,glyphs,triangles,rasterized,fragments,placement_ms,oracle_ms,llvmpipe_ms,peak_mb,oracle_peak_mb" > "$OUT"
for spec in 48:1920:1080 12.5:1920:1080 5:1920:1080 2.5:1920:1080 2.5:3840:2160; do
    g=${spec%%:*}; rest=${spec#*:}; w=${rest%%:*}; h=${rest#*:}
    scene="$DIR/glyphs-$g-$w.toml"
    sed -e "s/^goal_spacing = .*/goal_spacing = $g/" -e "s/^width = .*/width = $w/" \
        -e "s/^height = .*/height = $h/" "$SRC" > "$scene"
    /usr/bin/time -v "$B" bench "$scene" --frames "$FRAMES" > "$DIR/out" 2> "$DIR/err"
    /usr/bin/time -v "$B" bench "$scene" --frames 1 --cpu-only > /dev/null 2> "$DIR/cpu"
    cpu_mb=$(awk '/Maximum resident set size/ { printf "%.0f", $NF / 1024 }' "$DIR/cpu")
    awk -v g="$g" -v w="$w" -v h="$h" -v c="$cpu_mb" '
        /glyphs, .* triangles generated/ {
            for (i = 1; i <= NF; i++) {
                if ($(i+1) == "glyphs,") n = $i
                if ($(i+1) == "triangles" && $(i+2) == "generated,") t = $i
                if ($(i+1) == "rasterized,") r = $i
                if ($(i+1) == "fragments") f = $i
            }
        }
        /^placement / { p = $2 }
        /^oracle \(CPU\)/ { o = $3 }
        /^GPU path/ { l = $3 }
        /Maximum resident set size/ { m = $NF / 1024 }
        END { printf "%s,%s,%s,%s,%s,%s,%s,%s,%s,%s,%.0f,%s\n", g, w, h, n, t, r, f, p, o, l, m, c }
    ' "$DIR/out" "$DIR/err" >> "$OUT"
    tail -1 "$OUT"
done

# The surface scene's .lr file is made, not committed (see the scene's comments).
[ -f benches/scenes/surface-dunes-10k.lr ] ||
    "$B" lr dunes --elements 10000 --order 3 -o benches/scenes/surface-dunes-10k.lr
echo "scene,run,threads,oracle_ms" > "$THREADS"
for run in $(seq 1 "$RUNS"); do
    for scene in glyphs-10k surface-dunes; do
        for t in 1 2; do
            ms=$(RAYON_NUM_THREADS=$t "$B" bench "benches/scenes/$scene.toml" --cpu-only \
                --frames "$FRAMES" 2>&1 | awk '/^oracle \(CPU\)/ { print $3 }')
            echo "$scene,$run,$t,$ms" | tee -a "$THREADS"
        done
    done
done
