#!/usr/bin/env bash
# The suite runner end to end: isolation of crashing, hanging, memory-hungry
# and NaN plugins; durability under SIGKILL and --resume; SIGINT; shards
# merged; malformed suites; capabilities; reports; the CI baseline.
set -uo pipefail
bin=$1
src=$2
build=$(dirname "$(dirname "$bin")")
faults=$build/tests/fault_plugins
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
ok() { echo "ok: $*"; }
q() { sqlite3 "$1" "$2"; }
export TRAJBENCH=$bin  # scripts/baseline calls trajbench compare.
# Waits (up to 15 s) until database $1 holds at least $2 runs.
wait_rows() {
  for _ in $(seq 1 300); do
    [ "$(q "$1" "SELECT COUNT(*) FROM runs" 2>/dev/null || echo 0)" -ge "$2" ] && return 0
    sleep 0.05
  done
  return 1
}

# 1. Faults: a row for each with the right status; the other runs finish.
"$bin" run "$src/tests/suites/faults.yaml" --plugin-dir "$faults" \
  --db "$tmp/faults.db" --jobs 2 >"$tmp/faults.log" 2>&1
rc=$?
[ "$rc" -eq 0 ] || fail "faults suite exited $rc: $(tail -5 "$tmp/faults.log")"
got=$(q "$tmp/faults.db" "SELECT problem || ':' || solver || ':' || status FROM runs ORDER BY problem, solver" | tr '\n' ' ')
want="double-integrator:c-hog-solver:out_of_memory double-integrator:chatty-solver:iteration_limit double-integrator:daemon-solver:iteration_limit double-integrator:exit-solver:error double-integrator:hang-solver:timeout double-integrator:hog-solver:out_of_memory double-integrator:ipopt:solved double-integrator:nan-solver:eval_error double-integrator:segfault-solver:crashed double-integrator:short-solver:error nan-dynamics:ipopt:eval_error "
[ "$got" = "$want" ] && ok "fault statuses" || fail "fault statuses: got '$got', want '$want'"
sig=$(q "$tmp/faults.db" "SELECT signal || ' ' || native_message FROM runs WHERE solver = 'segfault-solver'")
[[ "$sig" == "11 killed by signal 11"* ]] && ok "crash names its signal" || fail "crash message: $sig"
msg=$(q "$tmp/faults.db" "SELECT native_message FROM runs WHERE solver = 'hang-solver'")
[[ "$msg" == *"SIGKILL"* ]] && ok "hang escalated to SIGKILL" || fail "hang message: $msg"
tail=$(q "$tmp/faults.db" "SELECT stderr_tail FROM runs WHERE solver = 'hog-solver'")
[[ "$tail" == *"out of memory"* ]] && ok "stderr tail kept" || fail "stderr tail: $tail"
state=$(q "$tmp/faults.db" "SELECT state FROM experiments")
[ "$state" = completed ] && ok "experiment completed" || fail "experiment state $state"
# The result travels on its own channel: a plugin's prints are its stdout
# tail, never the result; one that exits without a result is an error.
out=$(q "$tmp/faults.db" "SELECT stdout_tail FROM runs WHERE solver = 'chatty-solver'")
[[ "$out" == *'"status": "solved"'* ]] && ok "plugin stdout kept as a tail" || fail "chatty stdout tail: '$out'"
msg=$(q "$tmp/faults.db" "SELECT error || '|' || verdict FROM runs WHERE solver = 'short-solver'")
[[ "$msg" == "the solver returned a point of "*" entries for an NLP of "*" variables (it reported solved)|failed" ]] &&
  ok "a wrong-length point is an error naming both sizes" || fail "short-solver: '$msg'"
msg=$(q "$tmp/faults.db" "SELECT error FROM runs WHERE solver = 'exit-solver'")
[[ "$msg" == *"without writing its result"* ]] && ok "exit without a result is an error" || fail "exit-solver error: '$msg'"
# Workers run with BLAS and OpenMP pinned to one thread, recorded with the
# libraries loaded (one or more: OpenBLAS maps libblas.so.3 and its own
# libopenblas).
pin=$(q "$tmp/faults.db" "SELECT threads || ' ' || json_extract(linear_algebra, '$.threads.OPENBLAS_NUM_THREADS') || ' ' || json_extract(linear_algebra, '$.threads.OMP_NUM_THREADS') || ' ' || (json_array_length(linear_algebra, '$.blas') >= 1) FROM runs WHERE solver = 'ipopt' AND problem = 'double-integrator'")
[ "$pin" = "1 1 1 1" ] && ok "threads pinned and recorded" || fail "threads/BLAS record: '$pin'"
cpu=$(q "$tmp/faults.db" "SELECT cpu_time > 0 AND solve_cpu_time >= 0 AND load_average >= 0 FROM runs WHERE solver = 'ipopt' AND problem = 'double-integrator'")
[ "$cpu" = 1 ] && ok "CPU time and load recorded" || fail "cpu_time/solve_cpu_time/load_average: '$cpu'"
# The workers came from the zygote; without it (TRAJBENCH_WORKER_ZYGOTE=0,
# and whenever it cannot start) each is forked from the runner and loads its
# own libraries, with the same results.
forked=$(q "$tmp/faults.db" "SELECT COUNT(*) FROM runs WHERE forked_from IS NOT 'zygote'")
grep -q "workers forked from a zygote with the run's libraries loaded" "$tmp/faults.log" &&
  [ "$forked" = 0 ] && ok "workers forked from the zygote, and recorded so" ||
  fail "no zygote ($forked runs not forked_from zygote): $(head -1 "$tmp/faults.log")"
TRAJBENCH_WORKER_ZYGOTE=0 "$bin" run "$src/tests/suites/faults.yaml" --plugin-dir "$faults" \
  --db "$tmp/direct.db" --jobs 2 >"$tmp/direct.log" 2>&1 || fail "faults suite without the zygote exited $?"
got=$(q "$tmp/direct.db" "SELECT problem || ':' || solver || ':' || status FROM runs ORDER BY problem, solver" | tr '\n' ' ')
forked=$(q "$tmp/direct.db" "SELECT COUNT(*) FROM runs WHERE forked_from IS NOT 'runner'")
grep -q "workers forked from the runner" "$tmp/direct.log" && [ "$got" = "$want" ] && [ "$forked" = 0 ] &&
  ok "fault statuses with workers forked from the runner" ||
  fail "without the zygote: got '$got', want '$want': $(head -1 "$tmp/direct.log")"
# solve --json prints clean JSON whatever a plugin prints.
"$bin" solve --plugin-dir "$faults" --problem double-integrator \
  --transcription hermite-simpson --solver chatty-solver --json \
  >"$tmp/solve.json" 2>"$tmp/solve.err"
python3 -c "import json,sys; r=json.load(open(sys.argv[1])); assert r['status']=='iteration_limit', r['status']" "$tmp/solve.json" &&
  grep -q '"feasible": true' "$tmp/solve.err" &&
  ok "solve --json is clean JSON, prints on stderr" || fail "solve --json: $(head -3 "$tmp/solve.json")"

# results/SCHEMA.md documents exactly the store's columns, their types and
# the version; its runs table is the run record's (`trajbench schema`).
"$bin" schema >"$tmp/fields.md"
python3 - "$src/results/SCHEMA.md" "$tmp/faults.db" "$tmp/fields.md" <<'PY' && ok "SCHEMA.md matches the store and the record" || fail "SCHEMA.md and the store differ"
import re, sqlite3, sys
text = open(sys.argv[1]).read()
con = sqlite3.connect(sys.argv[2])
fields = open(sys.argv[3]).read()
runs = text[text.index("## runs:"):]
runs = runs[:runs.index("\n## ", 1)]
if fields not in runs:
    print("the runs section of SCHEMA.md does not hold `trajbench schema` verbatim")
    sys.exit(1)
sql = {"text": "TEXT", "JSON": "TEXT", "integer": "INTEGER", "bool": "INTEGER", "real": "REAL"}
declared = {r[1]: r[2].split()[0] for r in con.execute("PRAGMA table_info(runs)")}
for line in fields.splitlines()[2:]:
    name, kind = [c.strip() for c in line.strip("|").split("|")][:2]
    if declared.get(name) != sql[kind]:
        print(f"runs.{name}: the record says {kind}, the store declares {declared.get(name)}")
        sys.exit(1)
for table, head in (("runs", "## runs:"), ("experiments", "## experiments:")):
    part = text[text.index(head):]
    part = part[:part.index("\n## ", 1)]
    documented = set()
    in_columns = False  # Inside the table headed "| column | meaning |".
    for line in part.splitlines():
        if line.startswith("| column |") or line.startswith("| field |"):
            in_columns = True
            continue
        if not line.startswith("|"):
            in_columns = False
        m = re.match(r"\| ([a-z_0-9, ]+) \|", line)
        if in_columns and m:
            documented.update(c.strip() for c in m.group(1).split(","))
    actual = {r[1] for r in con.execute(f"PRAGMA table_info({table})")}
    if documented != actual:
        print(f"{table}: undocumented {sorted(actual - documented)}, not in the store {sorted(documented - actual)}")
        sys.exit(1)
version = con.execute("SELECT value FROM meta WHERE key = 'schema_version'").fetchone()[0]
if f"(now {version})" not in text:
    print(f"SCHEMA.md does not say schema version {version}")
    sys.exit(1)
PY

# 1b. The optimality certificate (tests/suites/certificate.yaml).
"$bin" run "$src/tests/suites/certificate.yaml" --plugin-dir "$faults" \
  --db "$tmp/cert.db" --jobs 2 >"$tmp/cert.log" 2>&1 || fail "certificate suite exited $?"
# Ipopt's solved cells: certified, and successes wherever feasible (two
# Hermite-Simpson cells overshoot a control bound between the points).
bad=$(q "$tmp/cert.db" "SELECT problem || '/' || transcription || ':' || verdict || ':' || COALESCE(kkt_stationarity, 'null') FROM runs WHERE solver = 'ipopt' AND status = 'solved' AND (certified IS NOT 1 OR success != feasible)")
n=$(q "$tmp/cert.db" "SELECT COUNT(*) FROM runs WHERE solver = 'ipopt' AND status = 'solved' AND success = 1")
[ -z "$bad" ] && [ "$n" -ge 14 ] && ok "Ipopt's solved cells certified ($n successes)" ||
  fail "Ipopt cells not certified ($n successes): $bad"
# The feasibility solver's points away from Ipopt's optimum: never
# certified nor a success; where feasible, uncertified by stationarity.
pairs="FROM runs f JOIN runs i ON f.problem = i.problem AND f.transcription = i.transcription AND f.intervals = i.intervals WHERE f.solver = 'feasibility-solver' AND i.solver = 'ipopt' AND i.success = 1 AND f.status = 'solved' AND abs(f.objective - i.objective) > 1e-6 * (1 + abs(i.objective))"
n=$(q "$tmp/cert.db" "SELECT COUNT(*) $pairs")
bad=$(q "$tmp/cert.db" "SELECT f.problem || '/' || f.transcription || ':' || f.verdict || ':' || f.kkt_stationarity $pairs AND (f.certified IS NOT 0 OR f.success IS NOT 0 OR f.kkt_multipliers != 'least_squares' OR (f.feasible = 1 AND (f.verdict != 'uncertified' OR NOT f.kkt_stationarity > 1e-5)))")
m=$(q "$tmp/cert.db" "SELECT COUNT(*) $pairs AND f.verdict = 'uncertified'")
[ -z "$bad" ] && [ "$n" -ge 8 ] && [ "$m" -ge 6 ] && ok "all $n non-minimizers uncertified and no success ($m feasible ones by stationarity)" ||
  fail "non-minimizers ($n, $m uncertified): $bad"
"$bin" report "$tmp/cert.db" --out "$tmp/cert.md" || fail "certificate report"
grep -q "uncertified" "$tmp/cert.md" && grep -q "KKT stationarity" "$tmp/cert.md" &&
  ok "report shows the verdict and the stationarity residual" || fail "certificate report lacks verdict/stationarity"

# 1b'. Mesh refinement through the runner (tests/suites/refine.yaml):
# Hermite-Simpson (mesh error h^4) and the trapezoid (h^3) reach 1e-7 on
# both problems, the trapezoid in more passes; multiple shooting stops
# after its one pass. Every pass is stored and the report shows them.
"$bin" run "$src/tests/suites/refine.yaml" --db "$tmp/refine.db" --jobs 2 \
  >"$tmp/refine.log" 2>&1 || fail "refine suite exited $?"
got=$(q "$tmp/refine.db" "SELECT problem || '/' || transcription || ':' || COALESCE(refine_stop, 'null') || ':' || COALESCE(refine_converged, 'null') || ':' || json_array_length(refine_passes) FROM runs ORDER BY problem, transcription")
want="brachistochrone/direct-transcription:tolerance:1:5
brachistochrone/hermite-simpson:tolerance:1:3
brachistochrone/multiple-shooting:not_collocation:0:1
bryson-denham/direct-transcription:tolerance:1:4
bryson-denham/hermite-simpson:tolerance:1:3
bryson-denham/multiple-shooting:not_collocation:0:1"
[ "$got" = "$want" ] && ok "refinement: where it converges, where it stops and why" ||
  fail "refinement stops: $got"
bad=$(q "$tmp/refine.db" "SELECT run_key FROM runs WHERE transcription != 'multiple-shooting' AND NOT (mesh_error <= 1e-7 AND success = 1 AND json_extract(refine_passes, '\$[' || (json_array_length(refine_passes) - 1) || '].mesh_error') = mesh_error AND json_extract(refine_passes, '\$[0].intervals') = 10 AND json_extract(refine, '$.tolerance') = 1e-7)")
[ -z "$bad" ] && ok "refined runs: the last pass is the result" || fail "refined runs: $bad"
"$bin" report "$tmp/refine.db" --out "$tmp/refine.md" || fail "refine report"
passes=$(q "$tmp/refine.db" "SELECT SUM(json_array_length(refine_passes)) FROM runs")
n=$(sed -n '/^### Mesh refinement/,/^###/p' "$tmp/refine.md" | grep -c '^| b.* | [0-9]* | [0-9]* | [0-9]* | ')
grep -qF '| 10 -> 26 (refined) | hermite-simpson/ipopt/linear |' "$tmp/refine.md" &&
  [ "$n" -eq "$passes" ] && ok "the report shows all $passes passes and the refined grids" ||
  fail "report: $n pass rows, $passes passes"

# 1c. A multiple-shooting run stopped early (3 iterations) leaves its joints
# open: infeasible by its continuity gap, and the record says so.
"$bin" solve --problem pendulum-swingup --transcription multiple-shooting \
  --solver ipopt --max-iterations 3 --json >"$tmp/early.json" 2>/dev/null
python3 - "$tmp/early.json" <<'PY' && ok "stopped multiple shooting: infeasible (dynamics), continuity gap recorded" || fail "stopped multiple shooting: $(head -c 300 "$tmp/early.json")"
import json, sys
r = json.load(open(sys.argv[1]))
assert r["status"] == "iteration_limit", r["status"]
assert r["verdict"] == "failed" and r["success"] is False, r["verdict"]
assert r["feasible"] is False and r["infeasible_parts"].split(",")[0] == "dynamics", r["infeasible_parts"]
assert r["defect_max"] is None and r["continuity_gap"] > 1e-4, r["continuity_gap"]
PY

# 1d. Versioned run keys: the same solver rebuilt (another version, another
# library) makes new keys for exactly its cells; the database keeps both.
v1=$build/tests/versioned_v1 v2=$build/tests/versioned_v2
"$bin" run "$src/tests/suites/versioned.yaml" --plugin-dir "$v1" --db "$tmp/ver.db" >/dev/null 2>&1 || fail "versioned suite v1 exited $?"
"$bin" run "$src/tests/suites/versioned.yaml" --plugin-dir "$v1" --db "$tmp/ver.db" --resume >/dev/null 2>&1
same=$(q "$tmp/ver.db" "SELECT COUNT(*) FROM runs WHERE experiment_id = 2")
"$bin" run "$src/tests/suites/versioned.yaml" --plugin-dir "$v2" --db "$tmp/ver.db" --resume >/dev/null 2>&1 || fail "versioned suite v2 exited $?"
rerun=$(q "$tmp/ver.db" "SELECT solver || ':' || problem FROM runs WHERE experiment_id = 3 ORDER BY problem" | tr '\n' ' ')
builds=$(q "$tmp/ver.db" "SELECT COUNT(DISTINCT build) FROM runs WHERE solver = 'versioned-solver' AND problem = 'lqr-scalar'")
ver=$(q "$tmp/ver.db" "SELECT group_concat(json_extract(plugins, '\$[2].version'), ' ') FROM (SELECT plugins FROM runs WHERE solver = 'versioned-solver' AND problem = 'lqr-scalar' ORDER BY experiment_id)")
if [ "$same" = 0 ] && [ "$rerun" = "versioned-solver:double-integrator versioned-solver:lqr-scalar " ] && [ "$builds" = 2 ] && [ "$ver" = "1.0 2.0" ]; then
  ok "a rebuilt plugin: --resume reran exactly its 2 cells, both builds kept"
else
  fail "versioned keys: same build reran $same, rebuilt reran '$rerun', $builds builds, versions '$ver'"
fi
rm -f "$tmp/ver1.db" "$tmp/ver2.db" "$tmp/ver12.db"
"$bin" run "$src/tests/suites/versioned.yaml" --plugin-dir "$v1" --db "$tmp/ver1.db" >/dev/null 2>&1
"$bin" run "$src/tests/suites/versioned.yaml" --plugin-dir "$v2" --db "$tmp/ver2.db" \
  --filter solver=versioned-solver >/dev/null 2>&1
"$bin" merge "$tmp/ver12.db" "$tmp/ver1.db" "$tmp/ver2.db" >/dev/null 2>"$tmp/merge.err"
n=$(q "$tmp/ver12.db" "SELECT COUNT(*) FROM runs")
grep -q "2 run(s) of $tmp/ver2.db are cells already present from another build" "$tmp/merge.err" && [ "$n" = 6 ] &&
  ok "merge keeps two builds' rows apart and says so" || fail "merge of two builds: $n rows, $(cat "$tmp/merge.err")"
"$bin" compare "$tmp/ver1.db" "$tmp/ver2.db" --format json >"$tmp/ver.json"
python3 - "$tmp/ver.json" <<'PY' && ok "compare of the two builds lists the rebuilt plugin's cells" || fail "compare of two builds: $(head -c 300 "$tmp/ver.json")"
import json, sys
r = json.load(open(sys.argv[1]))
cells = {c["cell"]: c for c in r["cells"]}
rebuilt = sorted(n for n, c in cells.items() if c["rebuilt"])
assert len(cells) == 4 and len(rebuilt) == 2, sorted(cells)
# ver2.db ran only the rebuilt solver: Ipopt's cells are "not in B".
assert r["regressions"] == 2, r["regressions"]
assert all("versioned-solver" in n for n in rebuilt), rebuilt
for n in rebuilt:
    assert cells[n]["rebuilt"][0].startswith("versioned-solver: 1.0#"), cells[n]["rebuilt"]
    assert "-> 2.0#" in cells[n]["rebuilt"][0], cells[n]["rebuilt"]
PY

# 2. SIGKILL in the middle of a suite: every finished run is kept, and
# --resume runs exactly the rest.
total=$("$bin" run "$src/tests/suites/grid.yaml" --dry-run | head -1 | sed 's/.*: \([0-9]*\) cells.*/\1/')
"$bin" run "$src/tests/suites/grid.yaml" --db "$tmp/kill.db" --jobs 1 >"$tmp/kill.log" 2>&1 &
pid=$!
wait_rows "$tmp/kill.db" 3
kill -KILL "$pid"
wait "$pid" 2>/dev/null
kept=$(q "$tmp/kill.db" "SELECT COUNT(*) FROM runs")
check=$(q "$tmp/kill.db" "PRAGMA integrity_check")
complete=$(q "$tmp/kill.db" "SELECT COUNT(*) FROM runs WHERE status = 'solved' AND objective IS NOT NULL")
if [ "$check" = ok ] && [ "$kept" -ge 3 ] && [ "$kept" -lt "$total" ] && [ "$complete" = "$kept" ]; then
  ok "killed runner left $kept of $total runs, database intact"
else
  fail "after SIGKILL: integrity '$check', $kept of $total runs kept, $complete complete"
fi
"$bin" run "$src/tests/suites/grid.yaml" --db "$tmp/kill.db" --jobs 2 --resume >"$tmp/resume.log" 2>&1 ||
  fail "resume exited $?"
now=$(q "$tmp/kill.db" "SELECT COUNT(*) FROM runs")
resumed=$(q "$tmp/kill.db" "SELECT COUNT(*) FROM runs WHERE experiment_id = (SELECT MAX(id) FROM experiments)")
if [ "$now" = "$total" ] && [ "$resumed" = $((total - kept)) ]; then
  ok "--resume ran exactly the $resumed missing runs"
else
  fail "--resume: $now runs in all (want $total), $resumed new (want $((total - kept)))"
fi

# The runner's zygote (its child) and the zygote's worker (its child), or
# nothing yet: "ZYGOTE WORKER" once both exist.
zygote_and_worker() {
  local zygote worker
  for _ in $(seq 1 100); do
    zygote=$(pgrep -P "$1" -x trajbench-zygot | head -1)
    worker=$([ -n "$zygote" ] && pgrep -P "$zygote" | head -1)
    [ -n "$worker" ] && echo "$zygote $worker" && return 0
    sleep 0.05
  done
}

# A worker does not outlive a killed runner (it would escape its time
# limit), nor does the zygote: the hanging solver ignores SIGTERM and never
# returns.
"$bin" run "$src/tests/suites/faults.yaml" --plugin-dir "$faults" --filter solver=hang-solver \
  --db "$tmp/orphan.db" >/dev/null 2>&1 &
pid=$!
read -r zygote worker <<<"$(zygote_and_worker "$pid")"
sleep 0.3
kill -KILL "$pid"
wait "$pid" 2>/dev/null
sleep 0.5
st=$(ps -o stat= -p "${worker:-1}" 2>/dev/null)
zst=$(ps -o stat= -p "${zygote:-1}" 2>/dev/null)
if [ -z "$worker" ]; then
  fail "no zygote and worker seen"
elif { [ -n "$st" ] && [[ "$st" != Z* ]]; } || { [ -n "$zst" ] && [[ "$zst" != Z* ]]; }; then
  fail "worker $worker (state $st) or zygote $zygote (state $zst) outlived the killed runner"
  kill -KILL "$worker" "$zygote"
else
  ok "the worker and the zygote died with their runner"
fi

# A zygote that dies during a run takes its running worker with it: that
# run is an error naming the zygote, and the others run, forked from the
# runner.
cat >"$tmp/zygote.yaml" <<'EOF'
name: zygote
problems:
  - problem: double-integrator
    intervals: 10
transcriptions: [hermite-simpson]
solvers: [hang-solver, ipopt]
grids: [10]
repetitions: 2
limits: {time: 2, grace: 1}
EOF
"$bin" run "$tmp/zygote.yaml" --plugin-dir "$faults" --db "$tmp/zygote.db" --jobs 1 >"$tmp/zygote.log" 2>&1 &
pid=$!
read -r zygote worker <<<"$(zygote_and_worker "$pid")"
sleep 0.3  # Past Ipopt's run, if it came first: the hanging one runs.
[ -n "$zygote" ] && kill -KILL "$zygote"
wait "$pid"
rc=$?
got=$(q "$tmp/zygote.db" "SELECT solver || ':' || status FROM runs ORDER BY solver, status" | tr '\n' ' ')
lost=$(q "$tmp/zygote.db" "SELECT COUNT(*) FROM runs WHERE status = 'error' AND native_message = 'the zygote that forked this worker ended, and the worker with it (SIGKILL)' AND forked_from = 'zygote'")
# After the zygote's death, the rest of the suite is forked from the runner.
after=$(q "$tmp/zygote.db" "SELECT COUNT(*) FROM runs WHERE forked_from = 'runner'")
if [ "$rc" = 0 ] && [ "$got" = "hang-solver:error hang-solver:timeout ipopt:solved ipopt:solved " ] && [ "$lost" = 1 ] && [ "$after" -ge 1 ]; then
  ok "a dead zygote: its worker's run an error naming it, the others run"
else
  fail "zygote killed: exit $rc, runs '$got', $lost named the zygote, $after forked from the runner: $(tail -3 "$tmp/zygote.log")"
fi

# 2b. A plugin's daemon (setsid, double fork) does not outlive its run.
export TRAJBENCH_TEST_DAEMON_PID=$tmp/daemon.pid
"$bin" run "$src/tests/suites/faults.yaml" --plugin-dir "$faults" --filter solver=daemon-solver \
  --db "$tmp/daemon.db" >/dev/null 2>&1 || fail "daemon suite exited $?"
unset TRAJBENCH_TEST_DAEMON_PID
dpid=$(cat "$tmp/daemon.pid" 2>/dev/null)
status=$(q "$tmp/daemon.db" "SELECT status FROM runs")
sleep 0.2
if [ -n "$dpid" ] && ! kill -0 "$dpid" 2>/dev/null && [ "$status" = iteration_limit ]; then
  ok "a plugin's daemon is killed when its run ends"
else
  fail "daemon ${dpid:-none} (status $status) still alive: $(ps -o pid,ppid,stat,cmd -p "${dpid:-1}" | tail -1)"
  [ -n "$dpid" ] && kill -KILL "$dpid" 2>/dev/null
fi

# 3. SIGINT stops cleanly: finished runs kept, experiment interrupted.
"$bin" run "$src/tests/suites/grid.yaml" --db "$tmp/int.db" --jobs 1 >"$tmp/int.log" 2>&1 &
pid=$!
wait_rows "$tmp/int.db" 2
kill -INT "$pid"
wait "$pid"
rc=$?
state=$(q "$tmp/int.db" "SELECT state FROM experiments")
n=$(q "$tmp/int.db" "SELECT COUNT(*) FROM runs")
if [ "$rc" -eq 130 ] && [ "$state" = interrupted ] && [ "$n" -ge 2 ]; then
  ok "SIGINT: exit 130, experiment interrupted, $n runs kept"
else
  fail "SIGINT: exit $rc, state '$state', $n runs"
fi

# 3b. As scancel does: SIGTERM to the runner, its zygote and every worker
# at once. The stopped workers are not recorded (no `crashed: signal 15`),
# and --resume completes the suite; SIGHUP stops the runner as SIGTERM does.
# The cells take milliseconds: a runner that finished all of them before
# the signal arrived (exit 0) tested nothing, and the case starts again
# (three times at most).
for attempt in 1 2 3; do
  rm -f "$tmp/term.db" "$tmp/term.db-wal" "$tmp/term.db-shm"
  "$bin" run "$src/tests/suites/grid.yaml" --db "$tmp/term.db" --jobs 2 >"$tmp/term.log" 2>&1 &
  pid=$!
  for _ in $(seq 1 300); do
    n=$(q "$tmp/term.db" "SELECT COUNT(*) FROM runs" 2>/dev/null || echo 0)
    kids=$(pgrep -P "$pid")
    workers=$(for k in $kids; do pgrep -P "$k"; done)
    [ "${n:-0}" -ge 2 ] && [ -n "$workers" ] && break
    sleep 0.02
  done
  kill -TERM "$pid" $kids $workers 2>/dev/null
  wait "$pid"
  rc=$?
  [ "$rc" != 0 ] && break
  echo "note: the runner finished before SIGTERM (attempt $attempt)"
done
crashed=$(q "$tmp/term.db" "SELECT COUNT(*) FROM runs WHERE status = 'crashed'")
"$bin" run "$src/tests/suites/grid.yaml" --db "$tmp/term.db" --jobs 2 --resume >/dev/null 2>&1 || fail "resume after SIGTERM exited $?"
after=$(q "$tmp/term.db" "SELECT COUNT(*) || ' ' || SUM(status = 'solved') FROM runs")
[ "$rc" = 130 ] && [ "$crashed" = 0 ] && [ "$after" = "$total $total" ] &&
  ok "SIGTERM to runner and workers: no stopped worker recorded, --resume completes" ||
  fail "SIGTERM to all: exit $rc, $crashed crashed rows, after resume '$after' (want $total $total)"
"$bin" run "$src/tests/suites/grid.yaml" --db "$tmp/hup.db" --jobs 1 >/dev/null 2>&1 &
pid=$!
wait_rows "$tmp/hup.db" 1
kill -HUP "$pid"
wait "$pid"
rc=$?
state=$(q "$tmp/hup.db" "SELECT state FROM experiments")
[ "$rc" = 130 ] && [ "$state" = interrupted ] && ok "SIGHUP stops cleanly" || fail "SIGHUP: exit $rc, state '$state'"

conc=$(q "$tmp/kill.db" "SELECT e.jobs || ':' || MIN(r.concurrent) || MAX(r.concurrent) FROM runs r JOIN experiments e ON e.id = r.experiment_id GROUP BY e.id ORDER BY e.id" | tr '\n' ' ')
[ "$conc" = "1:00 2:11 " ] && ok "runs under --jobs 2 are marked concurrent" || fail "concurrency marks: $conc"

# 4. Three shards merged equal the unsharded run in keys and statuses.
"$bin" run "$src/tests/suites/grid.yaml" --db "$tmp/all.db" --jobs 2 >/dev/null 2>&1
for k in 1 2 3; do
  "$bin" run "$src/tests/suites/grid.yaml" --db "$tmp/s$k.db" --shard $k/3 --jobs 2 >/dev/null 2>&1
done
"$bin" merge "$tmp/merged.db" "$tmp/s1.db" "$tmp/s2.db" "$tmp/s3.db" 2>/dev/null || fail "merge exited $?"
a=$(q "$tmp/all.db" "SELECT run_key, status FROM runs ORDER BY run_key")
b=$(q "$tmp/merged.db" "SELECT run_key, status FROM runs ORDER BY run_key")
s1=$(q "$tmp/s1.db" "SELECT COUNT(*) FROM runs")
if [ "$a" = "$b" ] && [ -n "$a" ] && [ "$s1" -lt "$total" ]; then
  ok "3 shards merged = unsharded ($total runs)"
else
  fail "sharded runs differ from the unsharded run"
fi
"$bin" merge "$tmp/merged.db" "$tmp/s1.db" 2>/dev/null && ok "merging identical rows again" ||
  fail "merging the same shard twice"
# A partial shard set is refused (a shard missing, one unfinished) unless
# --partial; nothing is created.
cp "$tmp/s2.db" "$tmp/s2i.db"
q "$tmp/s2i.db" "UPDATE experiments SET state = 'interrupted'"
"$bin" merge "$tmp/part.db" "$tmp/s1.db" "$tmp/s2i.db" >"$tmp/part.err" 2>&1
rc=$?
[ "$rc" = 2 ] && [ ! -e "$tmp/part.db" ] &&
  grep -q "the shard set is not complete; nothing merged" "$tmp/part.err" &&
  grep -q "suite grid in 3 shards: 2/3 interrupted, 3/3 missing" "$tmp/part.err" &&
  ok "a partial shard set is refused, naming the shards" || fail "partial shards: rc $rc, $(cat "$tmp/part.err")"
"$bin" merge "$tmp/part.db" "$tmp/s1.db" "$tmp/s2i.db" --partial >"$tmp/part.err" 2>&1 &&
  [ "$(q "$tmp/part.db" "SELECT COUNT(*) FROM runs")" -gt "$s1" ] &&
  grep -q "merging an incomplete shard set (--partial)" "$tmp/part.err" &&
  ok "--partial merges it, saying so" || fail "merge --partial: $(cat "$tmp/part.err")"
if "$bin" merge "$tmp/merged.db" "$tmp/all.db" 2>"$tmp/merge.err"; then
  fail "merging different results under the same keys succeeded"
else
  grep -q "already recorded with different results" "$tmp/merge.err" &&
    ok "conflicting keys refused" || fail "merge conflict message: $(cat "$tmp/merge.err")"
fi

# 5. Malformed suites exit 2 naming file, line and key.
expect_bad() {  # NAME PATTERN YAML
  local f="$tmp/$1.yaml"
  printf '%s\n' "$3" >"$f"
  local out rc
  out=$("$bin" run "$f" --db "$tmp/bad.db" 2>&1)
  rc=$?
  if [ "$rc" -eq 2 ] && grep -qF -- "$f:$2" <<<"$out"; then
    ok "$1: $out"
  else
    fail "$1: exit $rc, output: $out (wanted '$f:$2')"
  fi
}
base='problems: [double-integrator]
transcriptions: [hermite-simpson]'
expect_bad unknown_key "3:1: key 'solvrs': unknown key" "$base
solvrs: [ipopt]"
expect_bad unknown_plugin "3:11: key 'solvers': unknown solver 'snopt' (known: " "$base
solvers: [snopt]"
expect_bad wrong_type "4:14: key 'repetitions': expected an integer, got 'many'" "$base
solvers: [ipopt]
repetitions: many"
expect_bad empty_matrix "3:10: key 'solvers': empty list (empty matrix)" "$base
solvers: []"
expect_bad bad_yaml "4:7: bad YAML" "$base
solvers: [ipopt
limits: {time: 1}"
expect_bad bad_option "3:11: key 'solvers': solver 'ipopt': unknown Ipopt option 'tolerance'" "$base
solvers: [{name: ipopt, options: {tolerance: 1}}]"
[ ! -e "$tmp/bad.db" ] && ok "no database created for a malformed suite" ||
  fail "a malformed suite created a database"

# 6. Capabilities: --dry-run lists the cells that cannot run with the
# reason; the run records them as skipped without starting a worker.
cat >"$tmp/caps.yaml" <<'YAML'
problems: [double-integrator]
transcriptions: [hermite-simpson, no-hessian-transcription]
solvers: [needs-hessian-solver]
YAML
out=$("$bin" run "$tmp/caps.yaml" --plugin-dir "$faults" --dry-run 2>&1)
if grep -q "2 cells, 1 to run, 1 skipped by capability" <<<"$out" &&
  grep -q "needs an exact Hessian, which transcription 'no-hessian-transcription' does not provide" <<<"$out"; then
  ok "dry run lists the skipped cell and why"
else
  fail "dry run: $out"
fi
"$bin" run "$tmp/caps.yaml" --plugin-dir "$faults" --db "$tmp/caps.db" >/dev/null 2>&1
got=$(q "$tmp/caps.db" "SELECT transcription || ':' || status || ':' || COALESCE(exit_code, 'none') FROM runs ORDER BY transcription" | tr '\n' ' ')
[ "$got" = "hermite-simpson:iteration_limit:0 no-hessian-transcription:skipped:none " ] &&
  ok "skipped cell recorded without a worker" || fail "capability rows: $got"

# 7. Reports in every format.
for f in md csv json latex; do
  "$bin" report "$tmp/all.db" --format $f --out "$tmp/r.$f" || fail "report --format $f"
done
grep -q "Performance profile, solve time" "$tmp/r.md" && ok "markdown report" || fail "markdown report"
python3 -c "import json,sys; r=json.load(open(sys.argv[1])); assert len(r['runs'])==$total; assert r['profiles']['time']['rho']" "$tmp/r.json" &&
  ok "json report" || fail "json report"
[ "$(wc -l <"$tmp/r.csv")" -eq $((total + 1)) ] && ok "csv report" || fail "csv report"
# Tidy CSV: one column per scalar field of the run record (`trajbench
# schema`), in its order, each row as the store holds it; the histories and
# trajectories as tables of their own, row for row what the store has.
"$bin" report "$tmp/all.db" --format csv --table iterations >"$tmp/it.csv" &&
  "$bin" report "$tmp/all.db" --format csv --table trajectories >"$tmp/tr.csv" &&
  python3 - "$tmp/r.csv" "$tmp/fields.md" "$tmp/all.db" "$tmp/it.csv" "$tmp/tr.csv" <<'PY' && ok "tidy csv: every scalar field; iterations and trajectories tables" || fail "tidy csv"
import csv, json, sqlite3, sys
rows = list(csv.DictReader(open(sys.argv[1])))
fields = [[c.strip() for c in l.strip("|").split("|")] for l in open(sys.argv[2]).read().splitlines()[2:]]
want = [f[0] for f in fields if f[1] != "JSON"]
assert list(rows[0].keys()) == want, (list(rows[0].keys())[:5], want[:5])
con = sqlite3.connect(sys.argv[3])
db = {r[0]: r for r in con.execute("SELECT run_key, status_flag, error, success, nlp_variables, solver_label FROM runs")}
for r in rows:
    k = db[r["run_key"]]
    assert (r["status_flag"], r["error"], r["success"], r["solver_label"]) == (k[1] or "", k[2] or "", str(k[3]), k[5]), r["run_key"]
    assert r["nlp_variables"] == ("" if k[4] is None else str(k[4])), r["run_key"]
it = list(csv.DictReader(open(sys.argv[4])))
assert len(it) == con.execute("SELECT COUNT(*) FROM iterations").fetchone()[0] > 0, len(it)
tr = list(csv.DictReader(open(sys.argv[5])))
want = sum(len(json.loads(t)) * (nx + nu) for t, nx, nu in con.execute("SELECT t, nx, nu FROM trajectories"))
assert len(tr) == want > 0, (len(tr), want)
assert {r["kind"] for r in tr} == {"state", "control"}
PY
# Selections: --filter in run's language over the record's fields, --problem
# a glob on the problem, --columns the fields shown; the nested tables keep
# the selected runs' rows only.
"$bin" report "$tmp/all.db" --format csv --filter 'intervals=2*,status=solved' >"$tmp/f.csv" &&
  "$bin" report "$tmp/all.db" --format csv --problem 'cart*' --columns run_key,problem,intervals,objective >"$tmp/p.csv" &&
  "$bin" report "$tmp/all.db" --format json --filter 'problem!=cartpole' --columns problem,status,objective >"$tmp/c.json" &&
  "$bin" report "$tmp/all.db" --problem 'double*' --columns problem,objective,solve_time >"$tmp/c.md" &&
  "$bin" report "$tmp/all.db" --format csv --table iterations --problem 'double*' >"$tmp/fit.csv" &&
  python3 - "$tmp/all.db" "$tmp/f.csv" "$tmp/p.csv" "$tmp/c.json" "$tmp/c.md" "$tmp/fit.csv" <<'PY' && ok "report selections: --filter, --problem, --columns, nested tables" || fail "report selections"
import csv, json, sqlite3, sys
con = sqlite3.connect(sys.argv[1])
def keys(sql): return {r[0] for r in con.execute(sql)}
f = list(csv.DictReader(open(sys.argv[2])))
assert {r["run_key"] for r in f} == keys("SELECT run_key FROM runs WHERE CAST(intervals AS TEXT) LIKE '2%' AND status = 'solved'") != set(), len(f)
p = list(csv.reader(open(sys.argv[3])))
assert p[0] == ["run_key", "problem", "intervals", "objective"], p[0]
assert {r[0] for r in p[1:]} == keys("SELECT run_key FROM runs WHERE problem = 'cartpole'") != set()
runs = json.load(open(sys.argv[4]))["runs"]
assert runs and all(set(r) == {"problem", "status", "objective"} and r["problem"] != "cartpole" for r in runs), runs[:2]
assert len(runs) == len(keys("SELECT run_key FROM runs WHERE problem != 'cartpole'"))
md = open(sys.argv[5]).read()
assert "| N | method | problem | objective | solve_time |" in md and "cartpole" not in md, md[:800]
it = list(csv.DictReader(open(sys.argv[6])))
assert it and {r["run_key"] for r in it} <= keys("SELECT run_key FROM runs WHERE problem = 'double-integrator'")
PY
for bad in "--filter nosuch=1:unknown field 'nosuch'" "--columns nosuch:--columns: unknown field 'nosuch'" "--columns solver_settings --format csv:'solver_settings' holds JSON" "--filter status:malformed term 'status'"; do
  rc=0
  # shellcheck disable=SC2086
  "$bin" report "$tmp/all.db" ${bad%%:*} >/dev/null 2>"$tmp/sel.err" || rc=$?
  [ "$rc" = 2 ] && grep -qF -- "${bad#*:}" "$tmp/sel.err" && ok "report ${bad%%:*}: a usage error, named" ||
    fail "report ${bad%%:*}: exit $rc, $(cat "$tmp/sel.err")"
done
rc=0
"$bin" report "$tmp/all.db" --table iterations >/dev/null 2>"$tmp/table.err" || rc=$?
[ "$rc" = 2 ] && grep -q "give --format csv" "$tmp/table.err" && ok "--table without csv: a usage error, named" || fail "--table without csv: exit $rc, $(cat "$tmp/table.err")"

# Labels are escaped in every format: a '|' in Markdown, TeX's specials
# (no \input from a label).
cp "$tmp/all.db" "$tmp/esc.db"
q "$tmp/esc.db" "UPDATE runs SET method = 'a|b', problem_label = 'p}\\input{x}' WHERE rowid = 1"
"$bin" report "$tmp/esc.db" --out "$tmp/esc.md" && "$bin" report "$tmp/esc.db" --format latex --out "$tmp/esc.tex" &&
  grep -qF '| a\|b |' "$tmp/esc.md" && grep -qF 'p\}\textbackslash{}input\{x\}' "$tmp/esc.tex" && ! grep -qF '\input{x}' "$tmp/esc.tex" &&
  ok "labels escaped in Markdown and LaTeX" || fail "label escaping: $(grep -F 'a|b' "$tmp/esc.md" | head -1) / $(grep -F 'input' "$tmp/esc.tex" | head -1)"

# --shard is range-checked, never wrapped.
"$bin" run "$src/tests/suites/grid.yaml" --db "$tmp/wrap.db" --shard 4294967297/4294967298 >"$tmp/wrap.out" 2>&1; rc=$?
[ "$rc" = 2 ] && grep -q "expected K/N with 1 <= K <= N <= 2147483647" "$tmp/wrap.out" && [ ! -e "$tmp/wrap.db" ] &&
  ok "--shard out of range refused" || fail "--shard 4294967297/4294967298: rc $rc, $(cat "$tmp/wrap.out")"

# 7b. report and merge on what is not a results database: exit 2 with the
# name, and nothing created; report reads a database it cannot write.
"$bin" report "$tmp/missing.db" >"$tmp/miss.out" 2>&1; rc=$?
[ "$rc" = 2 ] && [ ! -e "$tmp/missing.db" ] && grep -q "no such database '$tmp/missing.db'" "$tmp/miss.out" &&
  ok "report of a missing database: exit 2, nothing created" || fail "report missing.db: rc $rc, $(cat "$tmp/miss.out")"
echo "not a database" >"$tmp/text.db"
"$bin" report "$tmp/text.db" >"$tmp/miss.out" 2>&1; rc=$?
[ "$rc" = 2 ] && grep -q "'$tmp/text.db' is not a trajbench results database" "$tmp/miss.out" && [ "$(cat "$tmp/text.db")" = "not a database" ] &&
  ok "report of a text file: exit 2, file untouched" || fail "report text.db: rc $rc, $(cat "$tmp/miss.out")"
sqlite3 "$tmp/other.db" "CREATE TABLE t (x)"
"$bin" report "$tmp/other.db" >"$tmp/miss.out" 2>&1; rc=$?
[ "$rc" = 2 ] && [ "$(sqlite3 "$tmp/other.db" "SELECT COUNT(*) FROM sqlite_master")" = 1 ] &&
  ok "report of a foreign SQLite file: exit 2, no schema written" || fail "report other.db: rc $rc, $(cat "$tmp/miss.out")"
"$bin" merge "$tmp/merged-none.db" "$tmp/all.db" "$tmp/missing.db" >"$tmp/miss.out" 2>&1; rc=$?
[ "$rc" = 2 ] && [ ! -e "$tmp/merged-none.db" ] && grep -q "no such database '$tmp/missing.db'" "$tmp/miss.out" &&
  ok "merge with a missing input: exit 2, no output" || fail "merge missing input: rc $rc, $(cat "$tmp/miss.out")"
"$bin" report "file:$tmp/all.db?mode=memory" >"$tmp/miss.out" 2>&1; rc=$?
[ "$rc" = 2 ] && grep -q "give a file path" "$tmp/miss.out" && ok "URI databases refused" || fail "URI database: rc $rc"
cp "$tmp/all.db" "$tmp/ro.db" && chmod 444 "$tmp/ro.db"
"$bin" report "$tmp/ro.db" --out "$tmp/ro.md" && grep -q "Summary per method" "$tmp/ro.md" &&
  ok "report reads a read-only database" || fail "report of a read-only database"

# 7c. compare: one method's cells made slower by 1 s in a copy of a run with
# 5 repetitions (the samples then separate: exact Mann-Whitney p = 2/252)
# are significant, the untouched ones are not; no regression.
"$bin" run "$src/tests/suites/compare_base.yaml" --filter 'problem=double-integrator*' \
  --db "$tmp/cmpA.db" --no-trajectories >/dev/null 2>&1 || fail "compare suite exited $?"
cp "$tmp/cmpA.db" "$tmp/cmpB.db"
q "$tmp/cmpB.db" "UPDATE runs SET solve_time = solve_time + 1, solve_cpu_time = solve_cpu_time + 1 WHERE solver_label = 'ipopt'"
"$bin" compare "$tmp/cmpA.db" "$tmp/cmpB.db" --format json --fail-on regression >"$tmp/cmp.json" ||
  fail "compare --fail-on regression exited $? without a regression"
python3 - "$tmp/cmp.json" <<'PY' && ok "compare: slowed cells significant, the others not" || fail "compare flags: $(head -c 400 "$tmp/cmp.json")"
import json, sys
r = json.load(open(sys.argv[1]))
cells = r["cells"]
assert len(cells) == 4 and r["regressions"] == 0, (len(cells), r["regressions"])
for c in cells:
    slowed = "/ipopt/" in c["method"]
    assert c["repetitions"] == [5, 5]
    assert c["significant"] == slowed, c
    if slowed:
        assert c["time_ratio"] > 2 and abs(c["mann_whitney_p"] - 2 / 252) < 1e-12, c
        assert c["time_ratio_interval"][0] > 1, c
    else:
        assert c["time_ratio"] == 1 and c["mann_whitney_p"] == 1, c
m = {x["method"]: x for x in r["methods"]}
assert m["hermite-simpson/ipopt/linear"]["significantly_slower"] == 2
assert m["hermite-simpson/ipopt-same/linear"]["significantly_slower"] == 0
PY
"$bin" compare "$tmp/cmpA.db" "$tmp/cmpB.db" --format csv >"$tmp/cmp.csv" && [ "$(wc -l <"$tmp/cmp.csv")" = 5 ] &&
  "$bin" compare "$tmp/cmpA.db" "$tmp/cmpB.db" >"$tmp/cmp.md" && grep -q "## Per method" "$tmp/cmp.md" &&
  ok "compare: csv and markdown" || fail "compare csv/md"
"$bin" compare "$tmp/cmpA.db" "$tmp/missing.db" >"$tmp/miss.out" 2>&1; rc=$?
[ "$rc" = 2 ] && [ ! -e "$tmp/missing.db" ] && ok "compare of a missing database: exit 2, nothing created" || fail "compare missing: rc $rc"
# Repetitions in the report: medians with intervals and CPU time.
"$bin" report "$tmp/cmpA.db" >"$tmp/cmpA.md" && grep -q "### Repetitions" "$tmp/cmpA.md" && grep -q "93.8%" "$tmp/cmpA.md" &&
  ok "report aggregates repetitions" || fail "report repetitions: $(grep -A3 Repetitions "$tmp/cmpA.md" | head -5)"

# 8. The CI baseline: identical results pass; a lost solve, a moved
# objective, a feasibility flip and solved -> acceptable fail.
"$src/scripts/baseline" write "$tmp/all.db" "$tmp/baseline.json" >/dev/null
cp "$tmp/baseline.json" "$tmp/baseline0.json"
good="(SELECT MIN(rowid) FROM runs WHERE status = 'solved' AND feasible = 1)"
cp "$tmp/all.db" "$tmp/flip.db"
q "$tmp/flip.db" "UPDATE runs SET feasible = 0, infeasible_parts = 'dynamics', verdict = 'infeasible', success = 0 WHERE rowid = $good"
if "$src/scripts/baseline" compare "$tmp/flip.db" "$tmp/baseline0.json" >"$tmp/bl.out"; then
  fail "baseline: a feasibility flip passed"
else
  grep -q "feasible -> infeasible (dynamics)" "$tmp/bl.out" && ok "baseline: a feasibility flip fails" ||
    fail "baseline output: $(cat "$tmp/bl.out")"
fi
cp "$tmp/all.db" "$tmp/acc.db"
q "$tmp/acc.db" "UPDATE runs SET status = 'acceptable' WHERE rowid = $good"
if "$src/scripts/baseline" compare "$tmp/acc.db" "$tmp/baseline0.json" >"$tmp/bl.out"; then
  fail "baseline: solved -> acceptable passed"
else
  grep -q "status solved -> acceptable" "$tmp/bl.out" && ok "baseline: solved -> acceptable fails" ||
    fail "baseline output: $(cat "$tmp/bl.out")"
fi
"$src/scripts/baseline" compare "$tmp/all.db" "$tmp/baseline.json" >/dev/null &&
  ok "baseline: same results pass" || fail "baseline compare of identical results"
python3 - "$tmp/baseline.json" <<'PY'
import json, sys
b = json.load(open(sys.argv[1]))
first = sorted(b["cells"])[0]
b["cells"][first]["objective"] *= 1 + 1e-3
json.dump(b, open(sys.argv[1], "w"))
PY
if "$src/scripts/baseline" compare "$tmp/all.db" "$tmp/baseline.json" >"$tmp/bl.out"; then
  fail "baseline: a moved objective passed"
else
  grep -q "objective .* (tolerance" "$tmp/bl.out" && ok "baseline: a moved objective fails" ||
    fail "baseline output: $(cat "$tmp/bl.out")"
fi
sqlite3 "$tmp/all.db" "UPDATE runs SET status = 'iteration_limit' WHERE rowid = 2"
if "$src/scripts/baseline" compare "$tmp/all.db" "$tmp/baseline.json" >"$tmp/bl.out"; then
  fail "baseline: a lost solve passed"
else
  grep -q "status solved -> iteration_limit" "$tmp/bl.out" && ok "baseline: a lost solve fails" ||
    fail "baseline output: $(cat "$tmp/bl.out")"
fi

# Plugin code never runs in the runner: libraries that crash, exit or hang
# at load are listed and the run goes on; a problem whose constructor
# crashes while the suite is read is an error naming it.
broken=$build/tests/broken_plugins
cat >"$tmp/loadfault.yaml" <<'EOF'
problems:
  - problem: double-integrator
    intervals: 10
transcriptions: [hermite-simpson]
solvers: [ipopt]
EOF
TRAJBENCH_LOAD_TIMEOUT=1 "$bin" run "$tmp/loadfault.yaml" --plugin-dir "$broken" \
  --db "$tmp/loadfault.db" >"$tmp/lf.log" 2>&1
rc=$?
n=$(q "$tmp/loadfault.db" "SELECT COUNT(*) FROM runs WHERE status = 'solved'" 2>/dev/null)
if [ "$rc" -eq 0 ] && [ "$n" = 1 ] &&
  grep -q "broken_crash_at_load.so not loaded: at load or in its entry point, the library crashed with signal 11" "$tmp/lf.log" &&
  grep -q "broken_exit_at_load.so not loaded: .*exited with code 0 without an answer" "$tmp/lf.log" &&
  grep -q "broken_hang_at_load.so not loaded: .*no answer within 1 s" "$tmp/lf.log"; then
  ok "libraries that crash, exit or hang at load: listed, the run goes on"
else
  fail "load faults: rc $rc, $n solved: $(cat "$tmp/lf.log")"
fi
sed 's/^transcriptions/  - problem: crash-in-constructor\ntranscriptions/' \
  "$tmp/loadfault.yaml" >"$tmp/ctor.yaml"
"$bin" run "$tmp/ctor.yaml" --plugin-dir "$faults" --db "$tmp/ctor.db" >"$tmp/ctor.log" 2>&1
rc=$?
if [ "$rc" -eq 1 ] && [ ! -e "$tmp/ctor.db" ] &&
  grep -q "ctor.yaml: reading the suite runs plugin code .* crashed with signal 11 (Segmentation fault) (in problem 'crash-in-constructor')" "$tmp/ctor.log"; then
  ok "a problem constructor that crashes at suite load is an error naming it"
else
  fail "constructor crash: rc $rc: $(cat "$tmp/ctor.log")"
fi

# One runner per database: the second is refused with the first one's pid,
# and the first goes on.
"$bin" run "$src/tests/suites/faults.yaml" --plugin-dir "$faults" \
  --db "$tmp/locked.db" --jobs 1 >"$tmp/first.log" 2>&1 &
first=$!
wait_rows "$tmp/locked.db" 1
"$bin" run "$src/tests/suites/faults.yaml" --plugin-dir "$faults" \
  --db "$tmp/locked.db" --resume >"$tmp/second.log" 2>&1
rc=$?
wait "$first"
rc1=$?
if [ "$rc" -eq 1 ] && [ "$rc1" -eq 0 ] &&
  grep -q "locked.db: another trajbench process (pid $first) is writing to this database" "$tmp/second.log" &&
  [ "$(q "$tmp/locked.db" "SELECT COUNT(*) FROM runs")" = 11 ] && [ ! -e "$tmp/locked.db.lock" ]; then
  ok "a second runner on one database is refused with the first's pid"
else
  fail "lock: second rc $rc, first rc $rc1: $(cat "$tmp/second.log")"
fi

# A full disk (a 300 kB tmpfs in a private mount namespace) stops the run
# with a message that names it, keeps what is recorded and marks the
# experiment failed.
mkdir -p "$tmp/small" "$tmp/fullcopy"
userns=""
[ "$(id -u)" -eq 0 ] || userns="-Ur"
# (--propagation unchanged: in a chroot / is no mount point to make private.)
unshare $userns -m --propagation unchanged sh -c 'mount -t tmpfs -o size=300k none "$1" && { "$2" run "$3" --db "$1/full.db" --jobs 1 >"$4" 2>&1; echo $? >"$5"; cp "$1"/full.db* "$6"; umount "$1"; }' \
  sh "$tmp/small" "$bin" "$src/tests/suites/grid.yaml" "$tmp/full.log" "$tmp/full.rc" "$tmp/fullcopy"
rc=$(cat "$tmp/full.rc" 2>/dev/null)
state=$(q "$tmp/fullcopy/full.db" "SELECT state FROM experiments" 2>/dev/null)
rows=$(q "$tmp/fullcopy/full.db" "SELECT COUNT(*) FROM runs" 2>/dev/null)
if [ "$rc" = 1 ] && [ "$state" = failed ] && [ "${rows:-0}" -ge 1 ] &&
  grep -q "cannot record a run: .*full.db: database or disk is full (.* bytes free in " "$tmp/full.log" &&
  grep -q "stopped after $rows recorded runs, which stay recorded; experiment 1 marked failed" "$tmp/full.log"; then
  ok "a full disk: named, $rows runs kept, experiment failed"
else
  fail "disk full: rc '$rc', state '$state', rows '$rows': $(cat "$tmp/full.log" 2>/dev/null)"
fi

# A memory limit too small for a solver's libraries: out of memory, never
# "unknown solver". From the zygote, which has them mapped, the worker says
# so with both sizes; a worker forked from the runner has dlopen's reason in
# its stderr tail.
cat >"$tmp/tiny.yaml" <<'EOF'
problems:
  - problem: double-integrator
    intervals: 10
transcriptions: [hermite-simpson]
solvers: [ipopt]
limits: {time: 20, memory_mb: 20}
EOF
"$bin" run "$tmp/tiny.yaml" --db "$tmp/tiny.db" --jobs 1 >/dev/null 2>&1
got=$(q "$tmp/tiny.db" "SELECT status FROM runs")
tail=$(q "$tmp/tiny.db" "SELECT stderr_tail FROM runs")
[ "$got" = out_of_memory ] &&
  [[ "$tail" =~ "the address space at the worker's start, "[0-9]+" MB (the runner's, with the plan's plugin libraries preloaded by the zygote), exceeds the memory limit of 20 MB" ]] &&
  ok "preloaded libraries larger than the memory limit: out_of_memory with both sizes" ||
  fail "tiny memory limit: status '$got', stderr '$tail'"
TRAJBENCH_WORKER_ZYGOTE=0 "$bin" run "$tmp/tiny.yaml" --db "$tmp/tiny0.db" --jobs 1 >/dev/null 2>&1
got=$(q "$tmp/tiny0.db" "SELECT status FROM runs")
tail=$(q "$tmp/tiny0.db" "SELECT stderr_tail FROM runs")
[ "$got" = out_of_memory ] && [[ "$tail" == *"failed to map segment"* ]] &&
  ok "a library that cannot be mapped under the memory limit: out_of_memory" ||
  fail "tiny memory limit without the zygote: status '$got', stderr '$tail'"

# MUMPS that cannot allocate its workspace (asked for a million times its
# estimate): Ipopt ends Restoration_Failed, and the run is out of memory
# with MUMPS's words, not diverged.
cat >"$tmp/mumps.yaml" <<'EOF'
problems:
  - problem: cartpole
    intervals: 50
transcriptions: [hermite-simpson]
solvers:
  - {name: ipopt, options: {mumps_mem_percent: 100000000}}
limits: {time: 20, memory_mb: 1000}
EOF
"$bin" run "$tmp/mumps.yaml" --db "$tmp/mumps.db" --jobs 1 >/dev/null 2>&1
got=$(q "$tmp/mumps.db" "SELECT status || '|' || native_message FROM runs")
[[ "$got" == "out_of_memory|Restoration_Failed: MUMPS returned INFO(1) =-13 - out of memory when trying to allocate "* ]] &&
  ok "MUMPS out of workspace: out_of_memory with its message" ||
  fail "MUMPS out of workspace: '$got'"

[ "$failures" -eq 0 ] || { echo "$failures failure(s)"; exit 1; }
