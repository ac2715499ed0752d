#!/usr/bin/env bash
# Render frame 12 of every shipped preset in Cycles and EEVEE at 320x180 into docs/renders/
# (<preset>_<engine>.png): the gallery the material is judged by. EEVEE compiles its shaders
# in software on the first render of each process (8-18 s a frame here, all told).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$root/scripts/venv.sh"
cd "$root"
mkdir -p docs/renders
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
for preset in $(python -m ocean_gerstner presets | cut -d' ' -f1); do
  for engine in CYCLES EEVEE; do
    samples=32; [ "$engine" = EEVEE ] && samples=16  # EEVEE's samples are slow in software GL
    python -m ocean_gerstner render --preset "$preset" --engine "$engine" --frames 12 \
      --size 320x180 --samples "$samples" --denoise --out "$tmp/$preset-$engine" | tail -n 1
    mv "$tmp/$preset-$engine/frame_0012.png" "docs/renders/${preset}_${engine,,}.png"
  done
done
# The sea to the horizon (FFT Cascades): camera heights in metres, both engines at 960x540 (EEVEE
# on software GL: 35-60 s a frame here, with the CLI's anisotropic filtering off), into
# docs/renders/<preset>_horizon_<h>m_<engine>.png. HORIZON_PRESETS restricts the presets.
for preset in ${HORIZON_PRESETS:-$(python -m ocean_gerstner presets | cut -d' ' -f1)}; do
  for shot in CYCLES:2 CYCLES:10 CYCLES:40 CYCLES:300 EEVEE:2 EEVEE:40; do
    engine="${shot%%:*}" height="${shot##*:}"
    args=(--size 960x540 --samples 32 --denoise)
    [ "$engine" = EEVEE ] && args=(--size 960x540 --samples 16)
    python -m ocean_gerstner render --preset "$preset" --model CASCADES --engine "$engine" \
      --camera-height "$height" --frames 12 "${args[@]}" --out "$tmp/$preset-$engine-$height" \
      | tail -n 1
    mv "$tmp/$preset-$engine-$height/frame_0012.png" \
      "docs/renders/${preset}_horizon_${height}m_${engine,,}.png"
  done
done
