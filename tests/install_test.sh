#!/usr/bin/env bash
# Installs the SDK, builds a plugin out of tree against it with
# find_package(trajbench), and loads that plugin through --plugin-dir.
set -euo pipefail
src=$1
build=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cmake --install "$build" --prefix "$work/prefix" > "$work/install.log"
cmake -S "$src/tests/install/example_plugin" -B "$work/build" \
  -DCMAKE_PREFIX_PATH="$work/prefix" -DCMAKE_BUILD_TYPE=Release > "$work/configure.log"
cmake --build "$work/build" > "$work/build.log"
plugin_dir="$work/build/plugins"
ls "$plugin_dir"

# The installed command finds the installed plugins next to it, and the
# out-of-tree one through --plugin-dir.
tb="$work/prefix/bin/trajbench"
listing=$("$tb" plugins --plugin-dir "$plugin_dir")
echo "$listing"
grep -q "initializer    example-hold" <<<"$listing"
! grep -q "failed to load" <<<"$listing"
out=$("$tb" solve --plugin-dir "$plugin_dir" --problem double-integrator \
  --transcription hermite-simpson --solver ipopt --init example-hold --json)
python3 - "$out" <<'PY'
import json, sys
r = json.loads(sys.argv[1])
assert r["status"] == "solved", r["status"]
assert abs(r["objective"] - 12) < 1e-8, r["objective"]
init = [p for p in r["plugins"] if p["role"] == "initializer"][0]
assert init["name"] == "example-hold", init
print("ok: out-of-tree initializer", init["path"], "objective", r["objective"])
PY
