#!/bin/bash
# The measurement scripts of results/benchmarks.md on small inputs:
# callback-share on a short solve (its parsing of Ipopt's timing
# statistics) and its errors for a solve that fails and a missing
# command; benchmark-table on a
# fixed Google Benchmark JSON (sized families, their exponent and the
# per-call table).
#   scripts_test.sh TRAJBENCH_BINARY SOURCE_DIR
set -u
bin=$1
src=$2
fail() { echo "FAIL: $*"; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

out=$("$src/scripts/callback-share" --binary "$bin" --runs 1 --intervals 20 \
  --transcription hermite-simpson --transcription multiple-shooting:integrator=rk4) ||
  fail "callback-share exited with $?: $out"
for t in "hermite-simpson" "multiple-shooting:integrator=rk4"; do
  row=$(grep -F "| $t |" <<<"$out") || fail "no row for $t in: $out"
  # share per run, median, pooled: numbers in [0, 100].
  share=$(awk -F'|' '{gsub(/ /, "", $3); print $3}' <<<"$row")
  python3 -c "import sys; v = float('$share'); sys.exit(0 if 0 <= v <= 100 else 1)" ||
    fail "share '$share' of $t is not a percentage: $row"
done

if out=$("$src/scripts/callback-share" --binary "$bin" --runs 1 --intervals 20 \
  --transcription no-such-transcription 2>&1); then
  fail "callback-share succeeded with an unknown transcription: $out"
fi
grep -q "trajbench exited with status [1-9]" <<<"$out" ||
  fail "callback-share's error does not give trajbench's exit status: $out"
grep -q "no-such-transcription" <<<"$out" ||
  fail "callback-share's error does not name the transcription: $out"
if out=$("$src/scripts/callback-share" --binary "$tmp/missing" --runs 1 2>&1); then
  fail "callback-share succeeded without a trajbench command: $out"
fi
grep -q "no trajbench command at $tmp/missing" <<<"$out" ||
  fail "callback-share's error does not name the missing command: $out"

cat >"$tmp/bench.json" <<'JSON'
{"benchmarks": [
 {"run_name": "x/hessian/50", "run_type": "iteration", "cpu_time": 10.0, "time_unit": "us"},
 {"run_name": "x/hessian/50", "run_type": "iteration", "cpu_time": 8.0, "time_unit": "us"},
 {"run_name": "x/hessian/512", "run_type": "iteration", "cpu_time": 102.4, "time_unit": "us"},
 {"run_name": "x/jacobian/512", "run_type": "iteration", "cpu_time": 51.2, "time_unit": "us"},
 {"run_name": "x/jacobian/50", "run_type": "iteration", "cpu_time": 5.0, "time_unit": "us"},
 {"run_name": "point/p/hessian", "run_type": "iteration", "cpu_time": 300.0, "time_unit": "ns"},
 {"run_name": "point/p/hessian", "run_type": "iteration", "cpu_time": 280.0, "time_unit": "ns"}
]}
JSON
out=$("$src/scripts/benchmark-table" --json "$tmp/bench.json") ||
  fail "benchmark-table exited with $?: $out"
# Minimum over repetitions (8.0 of 8.0 and 10.0), exponent of 8 -> 102.4
# over 50 -> 512 (log(12.8) / log(10.24) = 1.096), Hessian / Jacobian = 2.0.
grep -qF "| x/hessian | 8.0 | 102.4 |  | 1.10 | 2.0 |" <<<"$out" ||
  fail "benchmark-table's hessian row: $out"
grep -qF "| point/p/hessian | 280.0 |" <<<"$out" ||
  fail "benchmark-table's per-call row: $out"
echo "scripts: ok"
