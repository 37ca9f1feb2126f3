#!/usr/bin/env bash
# scripts/cluster/slurm-array.sh on a real, private, single-node Slurm
# cluster: munged, slurmctld and slurmd from Debian's packages, on the
# loopback, with their state in a temporary directory and random ports. A
# small suite runs as a 4-task array; one task is requeued mid-run (Slurm
# signals it, it stops and runs again with --resume); the merged database
# must equal the unsharded run in keys, statuses and objectives, and the
# user's sbatch arguments must reach the merge job. Then a submission whose
# task 3 fails must fail its merge job and leave the merged database as it
# was. The daemons are stopped by pid.
set -uo pipefail
bin=$(realpath "$1")
src=$(realpath "$2")
tmp=$(mktemp -d)
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
ok() { echo "ok: $* [${SECONDS}s]"; }
q() { sqlite3 -cmd ".timeout 5000" "$1" "$2"; }
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done
  sleep 1
  for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null; done
  [ -n "${KEEP:-}" ] || rm -rf "$tmp"
}
trap cleanup EXIT
# Waits (up to $2 s) for the command in $1 to succeed.
wait_for() {
  for _ in $(seq 1 $(($2 * 5))); do
    eval "$1" >/dev/null 2>&1 && return 0
    sleep 0.2
  done
  return 1
}
for tool in munged slurmctld slurmd sbatch squeue scontrol; do
  command -v "$tool" >/dev/null ||
    { echo "FAIL: $tool not found (scripts/install-deps installs slurm-wlm and munge)"; exit 1; }
done

# munge: a private key and socket.
mkdir -p "$tmp/munge" "$tmp/state" "$tmp/spool" "$tmp/log"
chmod 700 "$tmp/munge"
head -c 1024 /dev/urandom >"$tmp/munge/munge.key"
chmod 600 "$tmp/munge/munge.key"
munged --force --key-file="$tmp/munge/munge.key" --socket="$tmp/munge/socket" \
  --pid-file="$tmp/munge/munged.pid" --log-file="$tmp/munge/munged.log" \
  --seed-file="$tmp/munge/seed" || { echo "FAIL: munged did not start"; exit 1; }
wait_for "[ -s '$tmp/munge/munged.pid' ]" 10
pids+=("$(cat "$tmp/munge/munged.pid")")

user=$(id -un)
port=$((20000 + RANDOM % 20000))
host=$(hostname)
export SLURM_CONF=$tmp/slurm.conf
cat >"$SLURM_CONF" <<EOF
ClusterName=trajbench-test
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
AuthType=auth/munge
AuthInfo=socket=$tmp/munge/socket
CredType=cred/munge
SlurmUser=$user
SlurmdUser=$user
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/log/slurmctld.log
SlurmdLogFile=$tmp/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
ReturnToService=2
JobRequeue=1
MinJobAge=600
SwitchType=switch/none
PlugStackConfig=/dev/null
NodeName=tbnode NodeAddr=127.0.0.1 NodeHostname=$host CPUs=2 State=UNKNOWN
PartitionName=test Nodes=tbnode Default=YES MaxTime=INFINITE State=UP
EOF
slurmctld -f "$SLURM_CONF" || { echo "FAIL: slurmctld did not start"; exit 1; }
wait_for "[ -s '$tmp/slurmctld.pid' ]" 10
pids+=("$(cat "$tmp/slurmctld.pid")")
# slurmd needs the cgroup hierarchy the kernel runs (without systemd's
# help on cgroup v2: IgnoreSystemd). A chroot that binds /sys without its
# submounts (a debootstrapped test root) lacks it: then slurmd starts in a
# mount namespace of its own with the hierarchy mounted as /proc/self/cgroup
# lists it.
printf 'CgroupPlugin=autodetect\nIgnoreSystemd=yes\n' >"$tmp/cgroup.conf"
cat >"$tmp/slurmd.sh" <<'EOF'
if ! mountpoint -q /sys/fs/cgroup; then
  mount --make-rprivate /sys
  if [ "$(grep -vc '^0::' /proc/self/cgroup)" = 0 ]; then
    mount -t cgroup2 none /sys/fs/cgroup
  else
    mount -t tmpfs cgroup /sys/fs/cgroup
    while IFS=: read -r n ctl _; do
      if [ "$n" = 0 ]; then
        mkdir -p /sys/fs/cgroup/unified && mount -t cgroup2 none /sys/fs/cgroup/unified
      else
        dir=${ctl#name=}
        opts=$ctl
        [ "$dir" = "$ctl" ] || opts=none,$ctl
        mkdir -p "/sys/fs/cgroup/$dir" && mount -t cgroup -o "$opts" cgroup "/sys/fs/cgroup/$dir"
      fi
    done </proc/self/cgroup
  fi
fi
exec slurmd -f "$1" -N tbnode
EOF
unshare -m --propagation unchanged sh "$tmp/slurmd.sh" "$SLURM_CONF" ||
  { echo "FAIL: slurmd did not start: $(tail -5 "$tmp/log/slurmd.log")"; exit 1; }
wait_for "[ -s '$tmp/slurmd.pid' ]" 10
pids+=("$(cat "$tmp/slurmd.pid")")
wait_for "sinfo -h -o %T | grep -qx idle" 30 ||
  { echo "FAIL: the node did not come up: $(sinfo 2>&1; tail -5 "$tmp/log/"*.log)"; exit 1; }
ok "private cluster up (port $port)"

# The suite: 16 cells, half of them a solver that hangs until the time
# limit (3 s), so that every task runs for seconds and one can be requeued
# while it runs. The plugin path reaches the tasks through the environment
# (sbatch exports it).
export TRAJBENCH_PLUGIN_PATH=$(dirname "$(dirname "$bin")")/tests/fault_plugins
cat >"$tmp/suite.yaml" <<'EOF'
name: slurm
problems:
  - problem: cartpole
transcriptions: [hermite-simpson, multiple-shooting]
solvers: [ipopt, hang-solver]
grids: [50, 100, 150, 200]
limits: {time: 3, grace: 1}
EOF
"$bin" run "$tmp/suite.yaml" --db "$tmp/all.db" --jobs 2 >"$tmp/all.log" 2>&1 ||
  fail "the unsharded run: $(tail -3 "$tmp/all.log")"

# Every job is done when squeue lists none.
jobs_done() { [ -z "$(squeue -h -o %i)" ]; }
job_state() { scontrol show job "$1" | grep -o 'JobState=[A-Z_]*' | head -1 | cut -d= -f2; }

# Requeue the task whose shard holds the most hanging cells (at least two of
# the eight, by pigeonhole), once it has recorded a run: at least one
# hanging cell (3 s) is then still ahead of it, whatever the order. Which
# cells a shard holds follows from their keys, which change with the build;
# a shard of fast cells alone can be done before the requeue reaches it.
r=1 most=0
for k in 1 2 3 4; do
  n=$("$bin" run "$tmp/suite.yaml" --dry-run --shard "$k/4" | grep -c hang-solver)
  [ "$n" -gt "$most" ] && r=$k most=$n
done
[ "$most" -ge 2 ] || fail "no shard holds two hanging cells ($most)"
"$src/scripts/cluster/slurm-array.sh" "$tmp/suite.yaml" 4 "$tmp/out/merged.db" \
  -- --comment=trajbench-slurm-test >"$tmp/submit.log" 2>&1 ||
  { echo "FAIL: submission: $(cat "$tmp/submit.log")"; exit 1; }
array=$(sed -n 's/^submitted array job \([0-9]*\) .* merge job \([0-9]*\) .*/\1/p' "$tmp/submit.log")
merge=$(sed -n 's/^submitted array job \([0-9]*\) .* merge job \([0-9]*\) .*/\2/p' "$tmp/submit.log")
[ -n "$array" ] && [ -n "$merge" ] || { echo "FAIL: submission output: $(cat "$tmp/submit.log")"; exit 1; }
requeued_db=$tmp/out/merged.shards/shard-$r.db
if wait_for "[ \"\$(q '$requeued_db' 'SELECT COUNT(*) FROM runs' 2>/dev/null)\" -ge 1 ]" 120; then
  # Slurm holds a requeued job back (eligible two minutes on); once it is
  # pending again, StartTime=now makes it eligible at once, as an
  # administrator would.
  if scontrol requeue "${array}_$r" 2>"$tmp/requeue.err" &&
    wait_for "scontrol show job ${array}_$r | grep -q JobState=PENDING" 30 &&
    scontrol update JobId="${array}_$r" StartTime=now 2>>"$tmp/requeue.err"; then
    ok "task ${array}_$r requeued mid-run after $(q "$requeued_db" "SELECT COUNT(*) FROM runs") of its 4 runs"
  else
    fail "scontrol requeue: $(cat "$tmp/requeue.err")"
  fi
else
  fail "shard $r recorded nothing within 120 s: $(cat "$tmp/out/merged.shards/shard-$r.log" 2>&1)"
fi
wait_for jobs_done 300 || fail "jobs still queued after 300 s: $(squeue)"
[ "$(job_state "$merge")" = COMPLETED ] ||
  fail "merge job $merge: $(job_state "$merge"): $(cat "$tmp/out/merged.shards/merge.log")"
a=$(q "$tmp/all.db" "SELECT run_key, status, printf('%.10e', objective) FROM runs ORDER BY run_key")
b=$(q "$tmp/out/merged.db" "SELECT run_key, status, printf('%.10e', objective) FROM runs ORDER BY run_key" 2>&1)
if [ -n "$a" ] && [ "$a" = "$b" ]; then
  ok "4 shards on Slurm, one requeued, merged = the unsharded run ($(echo "$a" | wc -l) runs)"
else
  fail "merged database differs from the unsharded run: $(diff <(echo "$a") <(echo "$b") | head -10)"
fi
states=$(q "$requeued_db" "SELECT state FROM experiments ORDER BY id" | tr '\n' ' ')
[[ "$states" == "interrupted "*"completed " ]] && ok "the requeued shard: $states" ||
  fail "shard $r experiments: '$states'"
stopped=$(q "$tmp/out/merged.db" "SELECT COUNT(*) FROM runs WHERE status = 'crashed'")
[ "$stopped" = 0 ] && ok "no run recorded as crashed by the requeue" || fail "$stopped crashed runs"
scontrol show job "$merge" | grep -q "Comment=trajbench-slurm-test" &&
  ok "the user's sbatch arguments reach the merge job" || fail "merge job lacks the comment"
grep -c "trajbench run: suite slurm" "$tmp/out/merged.shards/shard-$r.log" | grep -qx 2 &&
  ok "the requeued task's log is appended to" || fail "shard-$r.log: $(cat "$tmp/out/merged.shards/shard-$r.log")"

# A failed task fails the merge, and the merged database stays as it was.
before=$(sha256sum "$tmp/out/merged.db")
cat >"$tmp/failing-trajbench" <<EOF
#!/usr/bin/env bash
[ "\${SLURM_ARRAY_TASK_ID:-}" = 3 ] && { echo "task 3 fails" >&2; exit 1; }
exec $(printf '%q' "$bin") "\$@"
EOF
chmod +x "$tmp/failing-trajbench"
rm -rf "$tmp/out/merged.shards"
TRAJBENCH=$tmp/failing-trajbench "$src/scripts/cluster/slurm-array.sh" \
  "$tmp/suite.yaml" 4 "$tmp/out/merged.db" >"$tmp/submit2.log" 2>&1 ||
  fail "second submission: $(cat "$tmp/submit2.log")"
merge2=$(sed -n 's/^submitted array job [0-9]* .* merge job \([0-9]*\) .*/\1/p' "$tmp/submit2.log")
wait_for jobs_done 300 || fail "second submission still queued after 300 s"
state=$(job_state "$merge2")
if [ "$state" = FAILED ] && [ "$(sha256sum "$tmp/out/merged.db")" = "$before" ] &&
  grep -q "shard-3.db" "$tmp/out/merged.shards/merge.log" &&
  grep -q "left as it was" "$tmp/out/merged.shards/merge.log"; then
  ok "a failed task fails the merge job, which keeps the merged database"
else
  fail "merge after a failed task: $state: $(cat "$tmp/out/merged.shards/merge.log")"
fi

[ "$failures" -eq 0 ] || { echo "$failures failure(s)"; exit 1; }
echo "all slurm checks passed"
