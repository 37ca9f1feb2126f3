#!/usr/bin/env bash
# scripts/plot draws from a database (Debian's matplotlib), PNG, SVG and PDF.
set -uo pipefail
bin=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
/usr/bin/python3 -c "import matplotlib" ||
  { echo "FAIL: no python3-matplotlib (scripts/install-deps installs it)"; exit 1; }
# The convergence plot needs two grids that converged: a run that did not
# is named with its error.
"$bin" run "$src/tests/suites/grid.yaml" --db "$tmp/p.db" --filter problem=cartpole \
  --jobs 2 >"$tmp/run.log" 2>&1 || { cat "$tmp/run.log"; echo "FAIL: run"; exit 1; }
failed=$(sqlite3 "$tmp/p.db" "SELECT intervals || ': ' || status || ': ' || \
  coalesce(error, '') FROM runs WHERE status NOT IN ('solved', 'acceptable')")
[ -z "$failed" ] || { echo "$failed"; echo "FAIL: runs that did not converge"; exit 1; }
"$src/scripts/plot" "$tmp/p.db" --out "$tmp/plots" --problem cartpole || { echo "FAIL: plot"; exit 1; }
for f in profile_time.png profile_time.svg profile_iterations.png \
  convergence_cartpole.png convergence_cartpole.svg convergence_cartpole.pdf trajectory_cartpole.png \
  trajectory_cartpole.svg trajectory_cartpole.pdf history_cartpole.png history_cartpole.pdf; do
  [ -s "$tmp/plots/$f" ] || { echo "FAIL: no $f"; exit 1; }
done
echo "ok: every plot written"
