#!/usr/bin/env bash
# The virtual environment with Blender as a Python module (tests/blender/requirements-bpy.txt),
# kept outside the clone in a cache folder named after the pinned versions, so a second run (or
# CI on the same machine) reuses it and a change of pins makes a new one.
#   scripts/bpy-venv.sh          create it if missing (installs the Debian packages it needs)
#   scripts/bpy-venv.sh --path   only print its interpreter's path (may not exist yet)
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
req="$here/tests/blender/requirements-bpy.txt"
key=$(grep -v '^\s*#' "$req" | grep -v '^\s*$' | sed 's/==/-/' | sort | paste -sd_ -)
cache="${SDF_CACHE_DIR:-${XDG_CACHE_HOME:-$HOME/.cache}/sdf-displace}"
venv="$cache/venv-$key"
python="$venv/bin/python"
if [ "${1:-}" = "--path" ]; then
  echo "$python"
  exit 0
fi
if [ -x "$python" ] && "$python" -c "import bpy, pytest" >/dev/null 2>&1; then
  echo "$python"
  exit 0
fi
# python3-venv for the environment; the X11 / GL client libraries bpy's wheel links
# (found with ldd on its libraries: no display is needed, the libraries must load).
"$here/scripts/install-deps.sh" --with-bpy
echo "Creating $venv (Blender as a Python module: a download of about 400 MB)" >&2
rm -rf "$venv"  # a half-made one from an interrupted run
mkdir -p "$cache"
/usr/bin/python3 -m venv "$venv"
"$python" -m pip install --quiet --disable-pip-version-check -r "$req"
"$python" -c "import bpy, pytest; print('bpy', bpy.app.version_string)" >&2
echo "$python"
