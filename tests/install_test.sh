#!/usr/bin/env bash
# Installs the SDK, builds plugins out of tree against it with
# find_package(trajbench) (an initializer, and a problem whose derivative
# code is generated at build time by trajbench_generate_derivatives), in
# Release and in Debug, and loads them through --plugin-dir.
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
grep -q "problem        example-pendulum" <<<"$listing"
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

# The same plugins built in Debug (NDEBUG undefined) load into the Release
# host and run: the loader compares build tags without NDEBUG.
cmake -S "$src/tests/install/example_plugin" -B "$work/debug" \
  -DCMAKE_PREFIX_PATH="$work/prefix" -DCMAKE_BUILD_TYPE=Debug > "$work/configure-debug.log"
cmake --build "$work/debug" > "$work/build-debug.log"
listing=$("$tb" plugins -v --strict --plugin-dir "$work/debug/plugins")
grep -q "problem        example-pendulum" <<<"$listing"
grep -q "\[built without NDEBUG\]" <<<"$listing"
out=$("$tb" solve --plugin-dir "$work/debug/plugins" --problem example-pendulum \
  --transcription hermite-simpson --solver ipopt --intervals 20 --json)
python3 - "$out" <<'PY'
import json, sys
r = json.loads(sys.argv[1])
assert r["status"] == "solved", r["status"]
problem = [p for p in r["plugins"] if p["role"] == "problem"][0]
assert ";debug;" in problem["build_tag"], problem
print("ok: Debug build loads and solves, tag", problem["build_tag"])
PY

# The out-of-tree problem uses its generated point Hessians, and solves by
# multiple shooting's exact Hessian and by Hermite-Simpson, to nearly the
# same optimum.
"$work/build/check_generated"
ms=$("$tb" solve --plugin-dir "$plugin_dir" --problem example-pendulum \
  --transcription multiple-shooting --solver ipopt --intervals 40 --json)
hs=$("$tb" solve --plugin-dir "$plugin_dir" --problem example-pendulum \
  --transcription hermite-simpson --solver ipopt --intervals 40 --json)
python3 - "$ms" "$hs" <<'PY'
import json, sys
ms, hs = (json.loads(a) for a in sys.argv[1:3])
for r in (ms, hs):
    assert r["status"] == "solved", (r["status"], r.get("message"))
problem = [p for p in ms["plugins"] if p["role"] == "problem"][0]
assert problem["name"] == "example-pendulum", problem
# Two discretizations of one problem at N = 40: their optima agree to the
# discretization error (HS's O(h^4) state error, RK4's one-step controls).
rel = abs(ms["objective"] - hs["objective"]) / hs["objective"]
assert rel < 1e-2, (ms["objective"], hs["objective"])
print("ok: out-of-tree problem", problem["path"], "objectives",
      ms["objective"], hs["objective"])
PY
