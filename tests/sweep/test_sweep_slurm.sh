#!/bin/sh
# test_sweep_slurm.sh BHLSIM SOURCE_DIR: bhlsim sweep --slurm on a real Slurm: a single-node
# cluster of this machine (tests/sweep/slurm_cluster.sh) runs the 20-case sweep through
# sbatch --array; its database equals the local run's case by case (every figure, byte for
# byte; the timings aside).  Then a job cancelled (scancel) part-way and the same command again:
# the sweep completes, no case that had finished runs again.  Skipped (77) when not root or when
# slurm cannot be started here.
set -u
B=$1
S=$2
[ "$(id -u)" = 0 ] || { echo "test_sweep_slurm: skipped: needs root (a local slurmctld)"; exit 77; }
for p in munged slurmctld slurmd sbatch squeue scancel sinfo sqlite3; do
    command -v $p >/dev/null 2>&1 ||
        { echo "test_sweep_slurm: skipped: $p is not installed (tools/setup.sh installs it)"; exit 77; }
done
W=$(mktemp -d "${TMPDIR:-/tmp}/bhl-sweep-slurm-XXXXXX")
C=$W/cluster
cleanup() {
    SLURM_CONF=$C/slurm.conf scancel --quiet --name=bhlsim-relief_payload 2>/dev/null
    sh "$S/tests/sweep/slurm_cluster.sh" stop "$C"
    rm -rf "$W"
}
trap cleanup EXIT
trap 'exit 1' INT TERM
if ! sh "$S/tests/sweep/slurm_cluster.sh" start "$C"; then
    echo "test_sweep_slurm: skipped: slurm could not be started on this machine"
    exit 77
fi
export SLURM_CONF=$C/slurm.conf
fails=0
fail() { echo "FAIL: $*" >&2; fails=$((fails + 1)); }
count() { if [ -f "$2" ]; then grep -c "$1" "$2"; else echo 0; fi; }
SW=$S/tests/sweep/data/relief_payload.json
q() { sqlite3 -batch -noheader "$1/sweep.db" "$2"; }
db_figures() {
    q "$1" "SELECT * FROM results ORDER BY case_index, key" &&
        q "$1" "SELECT * FROM pins ORDER BY case_index, pin" &&
        q "$1" "SELECT case_index, dir, params, crack_bar, payload_kg, status, exit_code, message,
                verb, scenario_sha256, machine_sha256 FROM cases ORDER BY case_index"
}
complete() { for d in "$1"/cases/*/; do [ -f "$d/out/.bhlsim-output" ] && basename "$d"; done; }
now() { date +%s.%N; }

# ---- the reference: the same sweep on this machine's cores
t0=$(now)
"$B" sweep "$SW" --out "$W/local" --jobs 2 --quiet || fail "the local sweep failed"
t1=$(now)
db_figures "$W/local" >"$W/fig-local"

# ---- through sbatch: 20 cases, 3 per array task (7 tasks)
BHL_SWEEP_TRACE=$W/trace-s "$B" sweep "$SW" --out "$W/slurm" --slurm --cases-per-task 3 --wait \
    --quiet 2>"$W/err-s" || fail "the Slurm sweep failed: $(cat "$W/err-s")"
t2=$(now)
grep -q '^bhlsim sweep: submitted job [0-9]*: 20 cases in 7 array tasks' "$W/err-s" ||
    fail "no job id reported: $(cat "$W/err-s")"
job=$(sed -n 's/^bhlsim sweep: submitted job \([0-9]*\):.*/\1/p' "$W/err-s")
[ "$(awk '{print $2}' "$W/slurm/slurm/jobs")" = "$job" ] || fail "slurm/jobs does not hold job $job"
[ "$(ls "$W/slurm/slurm/" | grep -c '^job-1-[0-9]*\.log$')" = 7 ] || fail "not 7 task logs"
[ "$(count '^done ' "$W/trace-s")" = 20 ] || fail "not 20 runs through Slurm: $(count '^done ' "$W/trace-s")"
# the tasks ran on the node, in several processes
[ "$(awk '$1 == "done" {print $3}' "$W/trace-s" | sort -u | wc -l)" -ge 7 ] || fail "fewer runner processes than tasks"
db_figures "$W/slurm" >"$W/fig-slurm"
cmp -s "$W/fig-local" "$W/fig-slurm" || { fail "the Slurm database differs from the local one"; diff "$W/fig-local" "$W/fig-slurm" | head -5 >&2; }
[ "$(q "$W/slurm" "SELECT count(*) FROM results")" -gt 2000 ] || fail "few results"
echo "test_sweep_slurm: local (2 workers) $(echo "$t1 - $t0" | bc) s, Slurm (7 tasks, 2 CPUs) $(echo "$t2 - $t1" | bc) s for 20 cases"
"$B" sweep --status "$W/slurm" 2>"$W/status" || fail "--status failed"
grep -q "20 cases: 20 done (20 ok, 0 failed), 0 running, 0 pending" "$W/status" || fail "--status: $(head -1 "$W/status")"

# ---- cancelled part-way: one case per task, one task at a time, scancel after three cases
BHL_SWEEP_TRACE=$W/trace-c1 "$B" sweep "$SW" --out "$W/cancel" --slurm --cases-per-task 1 \
    --throttle 1 --quiet 2>"$W/err-c" || fail "the submission failed: $(cat "$W/err-c")"
job=$(sed -n 's/^bhlsim sweep: submitted job \([0-9]*\):.*/\1/p' "$W/err-c")
[ -n "$job" ] || fail "no job id: $(cat "$W/err-c")"
for i in $(seq 1 600); do
    [ "$(count '^done ' "$W/trace-c1")" -ge 3 ] && break
    sleep 0.1
done
# the same command while the job runs: refused, it says which job
"$B" sweep "$SW" --out "$W/cancel" --slurm --quiet 2>"$W/err-busy"
rc=$?
[ $rc = 2 ] || fail "a second submission while the job runs: exit $rc"
grep -q "job $job is still queued or running" "$W/err-busy" || fail "busy: $(cat "$W/err-busy")"
scancel "$job"
for i in $(seq 1 300); do
    [ -z "$(squeue -h -j "$job" 2>/dev/null)" ] && break
    sleep 0.2
done
[ -z "$(squeue -h -j "$job" 2>/dev/null)" ] || fail "job $job did not go away after scancel"
complete "$W/cancel" >"$W/before"
n=$(wc -l <"$W/before")
[ "$n" -ge 3 ] && [ "$n" -lt 20 ] || fail "after scancel $n cases complete (want some, not all)"
"$B" sweep --status "$W/cancel" 2>"$W/status" || fail "--status after scancel"
grep -q "20 cases: $n done ($n ok, 0 failed)" "$W/status" || fail "--status after scancel: $(head -1 "$W/status")"
BHL_SWEEP_TRACE=$W/trace-c2 "$B" sweep "$SW" --out "$W/cancel" --slurm --cases-per-task 4 --wait \
    --quiet 2>"$W/err-c2" || fail "the sweep again failed: $(cat "$W/err-c2")"
grep -q "submitted job [0-9]*: $((20 - n)) cases" "$W/err-c2" || fail "the second job: $(cat "$W/err-c2")"
for c in $(cat "$W/before"); do
    grep -q "^start $(expr "$c" + 0) " "$W/trace-c2" && fail "case $c had finished and ran again"
done
cat "$W/trace-c1" "$W/trace-c2" | awk '$1 == "done" { n[$2]++ } END { for (c in n) if (n[c] != 1) print c }' >"$W/twice"
[ ! -s "$W/twice" ] || fail "cases finished more than once: $(cat "$W/twice")"
[ "$(complete "$W/cancel" | wc -l)" = 20 ] || fail "not every case complete after the second job"
db_figures "$W/cancel" >"$W/fig-cancel"
cmp -s "$W/fig-local" "$W/fig-cancel" || fail "the cancelled-and-resumed database differs from the local one"

[ $fails = 0 ] && echo "test_sweep_slurm: all passed" || echo "test_sweep_slurm: $fails failed"
[ $fails = 0 ]
