#!/usr/bin/env bash
# The Blender and render tests (tests/blender, tests/render) on several embedded Blenders: one
# cached venv per bpy wheel (Python 3.11, bpy==V, numpy/pytest/hypothesis/openexr/openjd-cli as
# pinned in requirements.txt), the add-on taken from this checkout through PYTHONPATH (no
# editable install, so one cache serves every checkout). Prints a summary line per version; exits non-zero if any
# version fails. Run before a version bump; CI (scripts/test.sh) stays on the 5.0 wheel.
#   bash scripts/test_matrix.sh [VERSIONS...] [-- PYTEST_ARGS...]   (default 4.2.23 4.5.17 5.0.1)
# OCEAN_MATRIX_VENVS: the venv cache folder (default ./.venv-matrix). About 1 GB per version.
set -uo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cache="${OCEAN_MATRIX_VENVS:-$root/.venv-matrix}"
versions=()
while [ $# -gt 0 ] && [ "$1" != "--" ]; do
  versions+=("$1")
  shift
done
[ "${1:-}" = "--" ] && shift
[ ${#versions[@]} -eq 0 ] && versions=(4.2.23 4.5.17 5.0.1)
py="${PYTHON:-python3.11}"
command -v "$py" >/dev/null 2>&1 || py=python3
if ! "$py" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))'; then
  echo "the bpy wheels need Python 3.11; found: $("$py" --version 2>&1)" >&2
  exit 1
fi
mkdir -p "$cache"
cache="$(cd "$cache" && pwd)"

# The pins of one version's venv: bpy==V plus requirements.txt's numpy, pytest, hypothesis,
# openexr and openjd-cli.
pins() {
  echo "bpy==$1"
  grep -E '^(numpy|pytest|hypothesis|openexr|openjd-cli)==' "$root/requirements.txt"
}

# Create or reuse $cache/bpy-V; reinstall only when its pins change (stamped like venv.sh).
# A lock per venv keeps two checkouts sharing the cache from installing into it at once.
ensure_venv() {
  local v="$1" venv="$cache/bpy-$1"
  local want
  want="$(pins "$v" | sha256sum | cut -d' ' -f1)"
  (
    flock 9
    if [ ! -x "$venv/bin/python" ]; then
      "$py" -m venv "$venv" || exit 1
    fi
    if [ "$(cat "$venv/.installed" 2>/dev/null)" != "$want" ]; then
      echo "installing bpy $v into $venv" >&2
      pins "$v" > "$venv/requirements.txt"
      "$venv/bin/python" -m pip install --quiet --disable-pip-version-check \
        -r "$venv/requirements.txt" || exit 1
      echo "$want" > "$venv/.installed"
    fi
  ) 9>"$cache/.lock-bpy-$v"
}

logs="$root/out/matrix"  # pytest's output per version
mkdir -p "$logs"
summaries=()
failed=0
for v in "${versions[@]}"; do
  log="$logs/bpy-$v.log"
  if ! ensure_venv "$v"; then
    summaries+=("bpy $v: FAILED to install (pip install bpy==$v)")
    failed=1
    continue
  fi
  echo "=== bpy $v: pytest tests/blender tests/render (log: $log)"
  start=$SECONDS
  (cd "$root" && PYTHONPATH="$root/addon" "$cache/bpy-$v/bin/python" -m pytest \
    -p no:cacheprovider tests/blender tests/render "$@") 2>&1 | tee "$log"
  rc=${PIPESTATUS[0]}
  # pytest's last line: "==== 3 failed, 97 passed, 1 skipped in 250.1s ====" (no "=" with -q).
  counts="$(grep -E '(passed|failed|errors?|skipped|deselected|collected|no tests ran).* in [0-9.]+s' \
    "$log" | tail -n 1 | sed -E 's/^=+ //; s/ =+$//; s/ in [0-9.]+s.*$//')"
  [ -n "$counts" ] || counts="no pytest summary"
  status=ok
  if [ "$rc" -ne 0 ]; then
    status="FAILED (exit status $rc)"
    failed=1
  fi
  summaries+=("bpy $v: $status: $counts, $((SECONDS - start)) s")
done
echo "=== matrix summary (venvs in $cache)"
printf '%s\n' "${summaries[@]}"
exit "$failed"
