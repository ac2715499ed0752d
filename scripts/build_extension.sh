#!/usr/bin/env bash
# Build the extension zip with Blender's own extension CLI (shipped in the bpy wheel) and
# validate it. The manifest is staged beside the add-on's __init__.py, as Blender requires.
# Usage: bash scripts/build_extension.sh [OUTPUT_DIR]   (default dist/); prints the zip's path.
# OCEAN_BUILD_PYTHON=/path/to/python builds and validates with that Python's bpy wheel (its own
# blender_ext.py and tags), e.g. the Blender under test, instead of ./.venv's (bpy 5.0.1).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if [ -n "${OCEAN_BUILD_PYTHON:-}" ]; then
  python() { "$OCEAN_BUILD_PYTHON" "$@"; }
else
  source "$root/scripts/venv.sh"
fi
out="$(mkdir -p "${1:-$root/dist}" && cd "${1:-$root/dist}" && pwd)"
# The wheel's Blender scripts live in site-packages/bpy/<version>/scripts (found without import).
bpy_dir="$(python -c 'import sysconfig; print(sysconfig.get_paths()["platlib"])')/bpy"
ext_cli="$(ls "$bpy_dir"/*/scripts/addons_core/bl_pkg/cli/blender_ext.py | head -n 1)"
tags="$(ls "$bpy_dir"/*/scripts/modules/_bpy_internal/extensions/tags.py | head -n 1)"
echo "extension CLI: $ext_cli" >&2
stage="$(mktemp -d)"
trap 'rm -rf "$stage"' EXIT
cp -r "$root/addon/ocean_gerstner" "$stage/ocean_gerstner"
cp "$root/blender_manifest.toml" "$stage/ocean_gerstner/"
cp -r "$root/shaders_osl" "$stage/ocean_gerstner/shaders_osl"  # osl.py looks here first
find "$stage" -name __pycache__ -prune -exec rm -rf {} +
# The manifest's wheels, unmodified from PyPI (kept in .cache/wheels between builds).
cache="$root/.cache/wheels"
mkdir -p "$cache" "$stage/ocean_gerstner/wheels"
for wheel in $(sed -n 's|^ *"\./wheels/\(.*\.whl\)",*$|\1|p' "$root/blender_manifest.toml"); do
  if [ ! -f "$cache/$wheel" ]; then
    IFS=- read -r name version py abi platform <<< "${wheel%.whl}"
    python -m pip download --quiet --disable-pip-version-check --no-deps --only-binary=:all: \
      --python-version 3.11 --implementation cp --abi "$abi" --platform "$platform" \
      --dest "$cache" "$name==$version" >&2
  fi
  cp "$cache/$wheel" "$stage/ocean_gerstner/wheels/"
done
version="$(sed -n 's/^version = "\(.*\)"/\1/p' "$root/blender_manifest.toml")"
zip="$out/ocean_gerstner-$version.zip"
python "$ext_cli" build --source-dir "$stage/ocean_gerstner" --output-filepath "$zip" \
  --valid-tags "$tags" >&2
python "$ext_cli" validate "$zip" --valid-tags "$tags" >&2
echo "$zip"
