#!/usr/bin/env bash
# The main job: render the demo animation (48 frames of a tropical swell, 480x270, Cycles CPU)
# from demo_blend/ocean_demo.blend, rebuilt first (about a second) so it matches the code.
# Frames go to out/demo/frame_####.png. Extra arguments go to the renderer, e.g.
#   bash scripts/demo.sh --frames 1-12 --size 320x180 --samples 8
# --scene boat (first argument) renders the boat demo instead: a boat crossing a moderate sea,
# floating and leaving a wake (24 frames, demo_blend/build_boat_demo.py) to out/boat/.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$root/scripts/venv.sh"
cd "$root"
name="demo" builder="demo_blend/build_demo.py" blend="demo_blend/ocean_demo.blend"
if [[ "${1:-}" == "--scene" ]]; then
  case "${2:-}" in
    boat) name="boat" builder="demo_blend/build_boat_demo.py" blend="demo_blend/boat_demo.blend" ;;
    *) echo "unknown scene '${2:-}' (known: boat)" >&2; exit 2 ;;
  esac
  shift 2
fi
echo "building $blend"
python "$builder"
python -m ocean_gerstner render --blend "$blend" --out "out/$name" "$@"
echo "$name frames: $root/out/$name/"
