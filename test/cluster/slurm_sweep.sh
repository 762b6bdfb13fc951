#!/bin/bash
# `berm_sim sweep --backend slurm` against a real single-node Slurm (issue #8):
# starts munged, slurmctld and slurmd on localhost (scripts/slurm-local, all
# files under a temporary folder), submits a 4-task array of tiny runs on one
# shared berm, one of them made to fail, and checks that
#   - the berm is generated once, by a berm array the run array waits for;
#   - the failed task is reported with its log, and the others' results are
#     collected (exit status 1);
#   - resubmitting submits that run alone, and it succeeds;
#   - a third submission has nothing to submit;
#   - `--collect` gives the same critical-velocity table and results as a
#     local sweep of the same runs (`--backend local`);
#   - with `--seeds 1,2` (issue #27) a berm task for seed 2 alone (seed 1's
#     berm is a copy), a run task per seed and speed, seed 1's results those
#     of the first sweep, and a row per seed with the spread over the seeds.
# Stops the daemons it started, by their PIDs.
#   slurm_sweep.sh BERM_SIM SOURCE_DIR
# Exit 77 (skipped, ctest's SKIP_RETURN_CODE) when not run as root (slurmd
# needs root), or when BERM_SIM_SKIP_SLURM=1 and the Slurm programs are missing.
set -u
BIN=$1
SRC=$2
WORK=$(mktemp -d /tmp/berm_sim_slurm_XXXXXX)
skip_or_fail() {
  echo "$1"
  if [ "${BERM_SIM_SKIP_SLURM:-0}" = 1 ]; then exit 77; fi
  exit 1
}
if [ "$(id -u)" -ne 0 ]; then
  echo "slurm_sweep: skipped: needs root to start slurmd"
  rmdir "$WORK"
  exit 77
fi
for b in munged slurmctld slurmd sbatch squeue scontrol; do
  PATH=/usr/sbin:$PATH command -v $b >/dev/null || skip_or_fail "slurm_sweep: $b missing (scripts/setup-deps cluster)"
done

cleanup() {
  "$SRC/scripts/slurm-local" stop "$WORK/cluster" >/dev/null 2>&1
  rm -rf "$WORK"
}
trap cleanup EXIT
trap 'exit 1' INT TERM  # ctest's timeout: still stop the daemons
fail=0
check() {  # check DESCRIPTION COMMAND...
  local what=$1
  shift
  if "$@"; then echo "ok: $what"; else echo "FAIL: $what"; fail=1; fi
}

"$SRC/scripts/slurm-local" start "$WORK/cluster" || exit 1
export SLURM_CONF=$WORK/cluster/slurm.conf
# sweep-task finds the package (truck URDF, meshes) the same way in the tasks.
export ROS_PACKAGE_PATH=$SRC${ROS_PACKAGE_PATH:+:$ROS_PACKAGE_PATH}

OUT=$WORK/sweep
# Four runs on one 5 m long Tri berm (about 1,200 coarse particles), 0.8 s each:
# time-limited, the truck reaches the C1 line between 30 and 40 km/h.
SWEEP=(--scenarios S2 --berms tri --heights 2 --speeds 10,20,30,40 --length 5 --max-time 0.8 --mem 1G
       --time 00:10:00 --no-charts --progress-interval 1 --out "$OUT")
# The 30 km/h run cannot write its folder: a file is in the way.
mkdir -p "$OUT/runs"
echo "in the way" >"$OUT/runs/S2_tri_H2_30kmh"

timeout 240 "$BIN" sweep --backend slurm --wait "${SWEEP[@]}" >"$WORK/out1.txt" 2>"$WORK/err1.txt"
status=$?
cat "$WORK/err1.txt" "$WORK/out1.txt"
S1=$OUT/slurm/submissions/1
check "first submission exits 1 (a task failed), got $status" test "$status" = 1
check "4-task run array" test "$(grep -c '^  - ' "$S1/runs.tasks")" = 4
check "1-task berm array" test "$(grep -c '^  - ' "$S1/berms.tasks")" = 1
check "run array submitted after the berm array" grep -q "^runs [0-9]" "$S1/jobs.txt"
check "the failed task is reported" grep -q "failed: S2_tri_H2_30kmh: array task [0-9]*_2 ended FAILED" "$WORK/err1.txt"
check "... with its log" grep -q "log: $S1/logs/runs_2.log" "$WORK/err1.txt"
check "... which says why" grep -q "cannot create the folder" "$S1/logs/runs_2.log"
check "3 results collected" test "$(tail -n +2 "$OUT/results.csv" | wc -l)" = 3
check "no half-written result of the failed run" test ! -e "$OUT/runs/S2_tri_H2_30kmh/result.json"

rm "$OUT/runs/S2_tri_H2_30kmh"
timeout 240 "$BIN" sweep --backend slurm --wait "${SWEEP[@]}" >"$WORK/out2.txt" 2>"$WORK/err2.txt"
status=$?
cat "$WORK/err2.txt" "$WORK/out2.txt"
S2=$OUT/slurm/submissions/2
check "resubmission exits 0, got $status" test "$status" = 0
check "it submits the failed run alone" test "$(grep -c '^  - ' "$S2/runs.tasks")" = 1
check "... which is S2_tri_H2_30kmh" grep -q "speed_kmh: 30}" "$S2/runs.tasks"
check "... on the shared berm (no second berm task)" test ! -e "$S2/berms.tasks"
check "4 results collected" test "$(tail -n +2 "$OUT/results.csv" | wc -l)" = 4

"$BIN" sweep --backend slurm "${SWEEP[@]}" >/dev/null 2>"$WORK/err3.txt"
check "a third submission has nothing to submit" grep -q "nothing to submit" "$WORK/err3.txt"
check "... and makes no submission folder" test ! -e "$OUT/slurm/submissions/3"

"$BIN" sweep --collect --no-charts --out "$OUT" >"$WORK/out4.txt" 2>"$WORK/err4.txt"
status=$?
cat "$WORK/err4.txt" "$WORK/out4.txt"
check "--collect exits 0, got $status" test "$status" = 0

# The same runs locally, on a copy of the same berm file.
LOCAL=$WORK/local
mkdir -p "$LOCAL/berms"
cp "$OUT/berms/"*.berm "$LOCAL/berms/"
"$BIN" sweep --backend local "${SWEEP[@]:0:12}" --all-speeds --no-charts --out "$LOCAL" >/dev/null 2>"$WORK/err5.txt" ||
  { cat "$WORK/err5.txt"; fail=1; }
check "critical_velocities.csv as a local sweep's" diff "$LOCAL/critical_velocities.csv" "$OUT/critical_velocities.csv"
check "results.csv as a local sweep's (but wall_s)" \
  diff <(cut -d, -f1-17,19 "$LOCAL/results.csv") <(cut -d, -f1-17,19 "$OUT/results.csv")
check "C1 critical velocity interpolated between 30 and 40 km/h" \
  grep -q "^S2,90,tri,2,[^,]*,C1,[^,]*,3[0-9.]*,interpolated,30,40," "$OUT/critical_velocities.csv"
echo "critical velocities:"
cat "$OUT/critical_velocities.csv"

# Two seeds at 30 and 40 km/h; seed 1's berm copied from the first sweep.
SEEDS=$WORK/seeds
mkdir -p "$SEEDS/berms"
cp "$OUT/berms/tri_H2_L5.berm" "$SEEDS/berms/"
SWEEP_SEEDS=(--scenarios S2 --berms tri --heights 2 --speeds 30,40 --seeds 1,2 --length 5 --max-time 0.8 --mem 1G
             --time 00:10:00 --no-charts --progress-interval 1 --out "$SEEDS")
timeout 240 "$BIN" sweep --backend slurm --wait "${SWEEP_SEEDS[@]}" >"$WORK/out6.txt" 2>"$WORK/err6.txt"
status=$?
cat "$WORK/err6.txt" "$WORK/out6.txt"
T=$SEEDS/slurm/submissions/1
check "seeds: submission exits 0, got $status" test "$status" = 0
check "seeds: one berm task, seed 2's" grep -q "^  - {.*seed: 2}  # berms/tri_H2_L5_s2.berm$" "$T/berms.tasks"
check "seeds: ... alone" test "$(grep -c '^  - ' "$T/berms.tasks")" = 1
check "seeds: 4 run tasks" test "$(grep -c '^  - ' "$T/runs.tasks")" = 4
check "seeds: seed 2's run folders named _s2" test -e "$SEEDS/runs/S2_tri_H2_s2_40kmh/result.json"
check "seeds: results.csv has a seed column" grep -q ",wall_s,seed,end_reason$" "$SEEDS/results.csv"
check "seeds: seed 1's runs as the first sweep's (but wall_s)" \
  diff <(grep -E '^S2_tri_H2_(30|40)kmh,' "$OUT/results.csv" | cut -d, -f1-17,19-) \
       <(grep -E '^S2_tri_H2_(30|40)kmh,' "$SEEDS/results.csv" | cut -d, -f1-17,19-)
check "seeds: two seed 2 runs" test "$(grep -c ',2,[a-z_]*$' "$SEEDS/results.csv")" = 2
check "seeds: a C1 row per seed, each over 2 seeds" \
  test "$(grep -cE '^S2,90,tri,2,[^,]*,C1,([^,]*,){9}[12],2,' "$SEEDS/critical_velocities.csv")" = 2
check "seeds: the table prints the spread" grep -qE "^S2_tri_H2 +C1 .* 2, " "$WORK/out6.txt"
echo "critical velocities over seeds 1 and 2:"
cat "$SEEDS/critical_velocities.csv"
exit $fail
