#!/usr/bin/env bash
# The whole test suite: the core and its stress tests on numpy 2.x (no bpy); then lint and
# everything with the embedded Blender (bpy 5.0.1, numpy 1.26 as Blender bundles).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
(VENV_NAME=.venv-numpy2 VENV_REQUIREMENTS=requirements-numpy2.txt source scripts/venv.sh \
  && python -m pytest -q -p no:cacheprovider tests/core tests/stress)
source scripts/venv.sh
ruff format --check .
ruff check .
python -m pytest "$@"
