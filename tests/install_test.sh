#!/usr/bin/env bash
# Installs the SDK, builds plugins out of tree against it with
# find_package(trajbench) (an initializer, and a problem whose derivative
# code is generated at build time by trajbench_generate_derivatives), in
# Release and in Debug, and loads them through --plugin-dir. Checks that the
# generator runs only when its inputs change.
set -euo pipefail
src=$1
build=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# `! cmd` is exempt from set -e: a check that something is absent fails here.
absent() {
  if grep -q -- "$1" <<<"$2"; then
    echo "FAIL: unexpected '$1' in:"
    echo "$2"
    exit 1
  fi
}
cmake --install "$build" --prefix "$work/prefix" > "$work/install.log"
# A copy of the examples, so that the test can touch their sources.
cp -r "$src/tests/install/example_plugin" "$work/example"
cmake -S "$work/example" -B "$work/build" \
  -DCMAKE_PREFIX_PATH="$work/prefix" -DCMAKE_BUILD_TYPE=Release > "$work/configure.log"
cmake --build "$work/build" > "$work/build.log"
grep -c "Generating derivative code" "$work/build.log" | grep -qx 1

# The derivative generator runs once per change of its inputs: not on a
# rebuild that changes nothing; once, under -j2 too, after its source
# changed, and then what includes the header (unchanged) is not recompiled.
rebuild=$(cmake --build "$work/build" -j2)
absent "Generating derivative code" "$rebuild"
touch "$work/example/generate_example_derivatives.cpp"
rebuild=$(cmake --build "$work/build" -j2)
[ "$(grep -c "Generating derivative code" <<<"$rebuild")" = 1 ]
absent "example_pendulum.cpp.o" "$rebuild"
echo "ok: the generator ran once after its source changed, never without"
plugin_dir="$work/build/plugins"
ls "$plugin_dir"

# The installed command finds the installed plugins next to it, and the
# out-of-tree one through --plugin-dir.
tb="$work/prefix/bin/trajbench"
listing=$("$tb" plugins --plugin-dir "$plugin_dir")
echo "$listing"
grep -q "initializer    example-hold" <<<"$listing"
grep -q "problem        example-pendulum" <<<"$listing"
absent "failed to load" "$listing"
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
cmake -S "$work/example" -B "$work/debug" \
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

# The out-of-tree solver: the installed conformance check passes it (every
# case; see core/src/host/conformance.h), the check fails a solver that
# breaks the contract (the test suite's feasibility solver, which calls a
# feasible point a solution), and the solver solves a problem to ipopt's
# optimum through the installed binary.
check=$("$tb" check "$plugin_dir/example_solver.so")
echo "$check"
grep -q "^ok   solver 'example-interior-point': hs071: solved" <<<"$check"
grep -q "^ok   solver 'example-interior-point': capabilities: " <<<"$check"
grep -q "^8 passed, 0 failed, 0 skipped$" <<<"$check"
if "$tb" check "$build/tests/fault_plugins/test_feasibility_solver.so" \
  > "$work/check-fault.log"; then
  echo "FAIL: check passed the feasibility solver"
  cat "$work/check-fault.log"
  exit 1
fi
grep -q "^FAIL solver 'feasibility-solver': rosenbrock" "$work/check-fault.log"
"$tb" check "$plugin_dir/example_pendulum.so" | tee "$work/check-problem.log"
grep -q "^ok   problem 'example-pendulum': derivatives" "$work/check-problem.log"
out=$("$tb" solve --plugin-dir "$plugin_dir" --problem bryson-denham \
  --transcription hermite-simpson --solver example-interior-point --json)
ref=$("$tb" solve --problem bryson-denham --transcription hermite-simpson \
  --solver ipopt --json)
python3 - "$out" "$ref" <<'PY'
import json, sys
r, ref = (json.loads(a) for a in sys.argv[1:3])
assert r["status"] == "solved" and r["success"], (r["status"], r["verdict"])
rel = abs(r["objective"] - ref["objective"]) / abs(ref["objective"])
assert rel < 1e-6, (r["objective"], ref["objective"])
print("ok: out-of-tree solver, bryson-denham objective", r["objective"],
      "ipopt", ref["objective"], "iterations", r["iterations"])
PY

# share/trajbench: the installed binary runs an installed suite, whose
# problem set it finds in share/trajbench/sets (no source path is compiled
# into it; run from elsewhere, without TRAJBENCH_SET_PATH), and the installed
# plot script draws the result.
share="$work/prefix/share/trajbench"
ls "$share/sets/quick.yaml" "$share/suites/default.yaml" "$share/scripts/plot" \
  "$share/scripts/cluster/slurm-array.sh"
(cd / && env -u TRAJBENCH_SET_PATH "$tb" run "$share/suites/default.yaml" \
  --db "$work/default.db" --jobs 2 \
  --filter 'problem=double-integrator,solver=ipopt' > "$work/run.log")
python3 - "$work/default.db" <<'PY'
import sqlite3, sys
rows = sqlite3.connect(sys.argv[1]).execute(
    "SELECT transcription, status, success, objective FROM runs").fetchall()
assert len(rows) == 5, rows  # every transcription of the tree
for t, status, success, objective in rows:
    # The harness's verdict, and the optimum 12 to the discretization error
    # at the set's N = 20: exact for the cubic and higher-degree state
    # schemes, 12.117 by the trapezoidal rule (O(h^2)).
    assert status == "solved" and success == 1, (t, status, success)
    assert abs(objective - 12) < 0.02 * 12, (t, objective)
print("ok: installed suite from share/trajbench:", sorted(r[0] for r in rows))
PY
"$share/scripts/plot" "$work/default.db" --out "$work/plots" --formats png > /dev/null
ls "$work/plots"/profile_time.png "$work/plots"/trajectory_double-integrator.png
echo "ok: installed plot script"
