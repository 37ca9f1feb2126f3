#!/usr/bin/env bash
# scripts/plot draws from a database (Debian's matplotlib), PNG and SVG.
set -uo pipefail
bin=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
if ! /usr/bin/python3 -c "import matplotlib" 2>/dev/null; then
  echo "skip: no python3-matplotlib"
  exit 0
fi
"$bin" run "$src/tests/suites/grid.yaml" --db "$tmp/p.db" --filter problem=cartpole \
  --jobs 2 >/dev/null 2>&1 || { echo "FAIL: run"; exit 1; }
"$src/scripts/plot" "$tmp/p.db" --out "$tmp/plots" --problem cartpole || { echo "FAIL: plot"; exit 1; }
for f in profile_time.png profile_time.svg profile_iterations.png \
  convergence_cartpole.png convergence_cartpole.svg trajectory_cartpole.png trajectory_cartpole.svg; do
  [ -s "$tmp/plots/$f" ] || { echo "FAIL: no $f"; exit 1; }
done
echo "ok: every plot written"
