#!/bin/bash
# `berm_sim run`, `sweep` and `validate` refuse bad input (issue #5): each case
# exits with status 2, names what is wrong, and writes no result.
#   run_errors.sh BERM_SIM
set -u
BIN=$1
HERE=$(cd "$(dirname "$0")" && pwd)
WORK=$(mktemp -d /tmp/berm_sim_cli_XXXXXX)
trap 'rm -rf "$WORK"' EXIT
cd "$WORK" || exit 1
fail=0
mkdir inputs  # input files the cases read (not counted as written)

# berm_file NAME MATERIAL_ID [HEADER_KEY=VALUE] (berm_fixture.sh)
. "$HERE/berm_fixture.sh"

# expect STATUS TEXT -- ARGS...: runs berm_sim ARGS, checks the exit status,
# that stderr contains TEXT, and that nothing was written in the folder.
expect() {
  local status=$1 text=$2
  shift 3
  timeout "${TIMEOUT:-300}" "$BIN" "$@" >out.txt 2>err.txt
  local got=$?
  local written
  written=$(ls -A | grep -v -e '^out.txt$' -e '^err.txt$' -e '^bad.yaml$' -e '^inputs$')
  if [ "$got" != "$status" ] || ! grep -q -- "$text" err.txt || [ -n "$written" ]; then
    echo "FAIL: berm_sim $*: status $got (want $status), stderr: $(head -1 err.txt), written: $written"
    fail=1
  else
    echo "ok: berm_sim $* -> $status: $(head -1 err.txt)"
  fi
  rm -rf -- $written
}

# expect_fast: expect, and berm_sim must be done within 2 s: the error comes
# before any simulation (TIMEOUT stops one that would simulate for long).
expect_fast() {
  local t0 ms
  t0=$(date +%s%N)
  TIMEOUT=20 expect "$@"
  ms=$(( ($(date +%s%N) - t0) / 1000000 ))
  if [ "$ms" -gt 2000 ]; then
    echo "FAIL: berm_sim ${*:4}: took $ms ms (want < 2 s)"
    fail=1
  fi
}

expect 2 "--scenario must be S1, S2, S3, S4 or back-analysis" -- run --scenario S7 --out r
expect 2 "--height must be in" -- run --height -1 --out r
expect 2 "--speed-kmh must be in (0, 200]" -- run --speed-kmh 250 --out r
expect 2 "--angle-deg must be in \[0, 90\]" -- run --scenario S3 --angle-deg 95 --out r
expect 2 "--angle-deg must be in \[0, 90\]" -- run --scenario S3 --angle-deg -5 --out r
expect 2 "--berm-file: cannot open 'missing.berm'" -- run --berm-file missing.berm --out r
expect 2 "--berm must be tri, tra1 or tra2" -- run --berm tra3 --out r
expect 2 "not a number" -- run --speed-kmh fast --out r
expect 2 "unknown option" -- run --sped-kmh 20 --out r
expect 2 "--h must be in \[1e-5, 0.01\] s" -- run --h 0.05 --out r
expect 2 "--h must be in \[1e-5, 0.01\] s" -- run --h 0 --out r
expect 2 "--iterations must be an integer in \[1, 10000\]" -- run --iterations 0 --out r
expect 2 "--iterations must be an integer in \[1, 10000\]" -- run --iterations 2.5 --out r
expect 2 "unknown scenario 'S5'" -- sweep --scenarios S5 --out s
expect 2 "heights must be in (0, 10]" -- sweep --heights 2,-3 --out s
expect 2 "speeds must be in (0, 200]" -- sweep --speeds 10,250 --out s
expect 2 "FROM:TO:STEP" -- sweep --speeds 30:10:5 --out s
expect 2 "S3 angles must be in" -- sweep --angles 0 --out s
expect 2 "--seeds must be an integer in .*, got '-2'" -- sweep --seeds 1,-2 --out s
expect 2 "--seeds must be an integer in .*, got '2.5'" -- sweep --seeds 1,2.5 --out s
expect 2 "seed 2 is given twice" -- sweep --seeds 2,1,2 --out s
expect 2 "--seed takes one seed" -- sweep --seed 1,2 --out s
expect 2 "unknown command" -- sprint
# Slurm sweeps (issue #8): refused before anything is written or submitted.
expect 2 "--backend must be local or slurm" -- sweep --backend pbs --out s
expect 2 "--mem must be a size" -- sweep --backend slurm --mem "4 GB" --out s
expect 2 "--time must be a time limit" -- sweep --backend slurm --time 2h --out s
expect 2 "berm_sim sets --array itself" -- sweep --backend slurm --sbatch-arg --array=1-3 --out s
expect 2 "--clusters/-M is not supported" -- sweep --backend slurm --sbatch-arg -Mother --out s
expect 2 "needs a path without spaces" -- sweep --backend slurm --out "s p"
expect 2 "--wait is for --backend slurm" -- sweep --wait --out s
expect 2 "--collect only reads the folder" -- sweep --collect --backend slurm --out s
expect 3 "not a sweep folder" -- sweep --collect --out s
expect 2 "sweep-task needs a task list" -- sweep-task
expect 3 "missing.tasks" -- sweep-task missing.tasks 0
expect 2 "INDEX must be a whole number" -- sweep-task missing.tasks -1
# A berm file with a valid checksum and a material id outside the material
# table (issue #30: it crashed the run) is refused, naming the file and the id.
berm_file mat40.berm 40
# (run makes its --out folder before it starts: it goes under inputs/.)
expect 3 "inputs/mat40.berm: particle 0 material: material id 40 is not in the material table" -- run --berm-file inputs/mat40.berm --max-time 0.1 --out inputs/r
berm_file mat6.berm 6
expect 3 "material id 6 is not in the material table" -- run --berm-file inputs/mat6.berm --max-time 0.1 --out inputs/r
# Format 1 (no names): the ids are taken as the run's, with a warning.
expect 3 "berm file format 1 stores material ids without their names" -- run --berm-file inputs/mat6.berm --max-time 0.1 --out inputs/r
# Format 2 names the materials (issue #30): one the run lacks is refused by name.
berm_file granite.berm 40 material.40=granite
expect 3 "inputs/granite.berm: material 'granite': the berm file's material 'granite' (file id 40, 1 particles) is not among this run's materials" -- run --berm-file inputs/granite.berm --max-time 0.1 --out inputs/r
# The resolution of a run on a berm file is the file's (PSD scale 1: full),
# not --resolution's default (coarse): the banner says it before the run.
berm_file full.berm 40 psd_scale=1
expect 3 "resolution full" -- run --berm-file inputs/full.berm --max-time 0.1 --out inputs/r
# A YAML file with a bad value is named.
printf 'scenario: S2\nspeed_kmh: 500\n' > bad.yaml
expect 2 "--speed-kmh must be in (0, 200]" -- run --file bad.yaml --out r
# YAML booleans (issue #30): YAML 1.1's (yes/no, on/off, true/false in three
# cases) and 1/0; anything else is refused naming the key and the value (the
# command line after it is not looked at).
printf 'json: maybe\n' > bad.yaml
expect 2 "json must be a boolean (true/false, yes/no, on/off, 1/0), got 'maybe'" -- run --file bad.yaml --speed-kmh 500 --out r
printf 'render: tRUE\n' > bad.yaml
expect 2 "render must be a boolean" -- run --file bad.yaml --speed-kmh 500 --out r
printf 'json: yes\nrender: Off\n' > bad.yaml
expect 2 "--speed-kmh must be in (0, 200]" -- run --file bad.yaml --speed-kmh 500 --out r
printf 'dry_run: maybe\n' > bad.yaml
expect 2 "dry_run must be a boolean (true/false, yes/no, on/off, 1/0), got 'maybe'" -- sweep --file bad.yaml --scenarios S5 --out s
for key in all_speeds retry_failed no_charts collect wait; do
  printf '%s: 2\n' "$key" > bad.yaml
  expect 2 "$key must be a boolean" -- sweep --file bad.yaml --scenarios S5 --out s
done
# A key given twice (issue #30: one value was silently ignored).
printf 'speed_kmh: 20\nscenario: S2\nspeed_kmh: 30\n' > bad.yaml
expect_fast 3 "bad.yaml: speed_kmh: key 'speed_kmh' is repeated (lines 1 and 3)" -- run --file bad.yaml --out r
# `dry_run: yes` is a dry run: it lists the runs and writes nothing.
printf 'dry_run: yes\nscenarios: [S1]\nheights: [2]\nspeeds: [5]\n' > bad.yaml
expect 0 "1 configurations x 1 seed(s) (1), 1 runs at most" -- sweep --file bad.yaml --out s
grep -q "^S1_tri_H2: 5 km/h" out.txt || { echo "FAIL: dry_run: yes did not list the run: $(cat out.txt)"; fail=1; }
rm -f bad.yaml
# Output paths that cannot be written are refused before anything runs
# (issue #30: they failed after the whole simulation). Root writes through
# permissions, so the paths lie under a regular file or in /proc.
touch inputs/afile
expect_fast 2 "--out: inputs/afile/sub: 'inputs/afile' exists and is not a folder" -- run --out inputs/afile/sub
expect_fast 2 "--out: /proc/berm_sim_cli_test/sub: cannot write into the folder '/proc'" -- run --out /proc/berm_sim_cli_test/sub
expect_fast 2 "--save-berm: inputs/afile/x.berm: 'inputs/afile' exists and is not a folder" -- run --save-berm inputs/afile/x.berm --out r
expect_fast 2 "--save-berm: inputs: is a folder, not a file" -- run --save-berm inputs --out r
expect_fast 2 "--impacts must be onset or all, got 'some'" -- run --impacts some --out r
expect_fast 2 "--out: inputs/afile/s: 'inputs/afile' exists and is not a folder" -- sweep --scenarios S1 --heights 2 --speeds 5 --out inputs/afile/s
expect_fast 2 "--save: inputs/afile/x.berm: 'inputs/afile' exists and is not a folder" -- validate berm-relax --length 3 --save inputs/afile/x.berm
expect_fast 2 "--report: inputs/afile/rep: 'inputs/afile' exists and is not a folder" -- validate all --quick --report inputs/afile/rep
# Issue #30, the small cases. Threads are bounded (1e12 aborted in libgomp),
# seeds are integers in range (1e30 became seed 0 through an undefined cast),
# scenarios match exactly (Z2 was taken as S2), a FIFO is no berm file (the
# run waited for a writer for ever).
expect_fast 2 "--threads must be an integer in 1-256" -- validate truck-static --threads 1e12
expect_fast 2 "--threads must be an integer in 1-256" -- validate truck-static --threads 300
expect_fast 2 "--seed must be an integer in \[0, 9000000000000000\], got '1e30'" -- run --seed 1e30 --out r
expect_fast 2 "--seed must be an integer in \[0, 9000000000000000\], got '-1'" -- run --seed -1 --out r
expect_fast 2 "--seed must be an integer in \[0, 9000000000000000\], got '2.5'" -- run --seed 2.5 --out r
expect_fast 2 "--seed must be an integer in \[0, 9000000000000000\], got '1e30'" -- sweep --seed 1e30 --out s
expect_fast 2 "--seed must be an integer in \[0, 9000000000000000\], got '9000000000000001'" -- validate berm-relax --seed 9000000000000001
expect_fast 2 "--scenario must be S1, S2, S3, S4 or back-analysis, got 'Z2'" -- run --scenario Z2 --out r
expect_fast 2 "--scenario must be S1, S2, S3, S4 or back-analysis, got 's2'" -- run --scenario s2 --out r
expect_fast 2 "--scenario must be S1, S2, S3, S4 or back-analysis, got '2'" -- run --scenario 2 --out r
expect_fast 2 "--samples must be an integer in 1-16" -- run --samples 1e30 --render --out r
mkfifo inputs/fifo
expect_fast 2 "--berm-file: 'inputs/fifo' is not a regular file" -- run --berm-file inputs/fifo --out r
expect_fast 3 "inputs/fifo: is not a regular file" -- run --file inputs/fifo --out r
expect_fast 3 "inputs/fifo: is not a regular file" -- validate berm-relax --psd inputs/fifo
# validate: a slip window shorter than the tilt box's step is refused before
# anything runs (`all` would run hours of checks first otherwise).
expect 2 "--slip-window must be 0 or at least the tilt box's time step" -- validate all --slip-window 0.001
expect 2 "--slip-window must be 0 or at least the tilt box's time step" -- validate tilt-box --h 0.004 --slip-window 0.003
expect 2 "--slip-window must be in \[0, 10\] s" -- validate tilt-box --slip-window 20
# Issue #31: every command parses its options with the one parser (cli.h):
# validate takes --file as run and sweep do, its keys checked alike.
printf 'threads: 300\n' > bad.yaml
expect_fast 2 "--threads must be an integer in 1-256" -- validate truck-static --file bad.yaml
printf 'slip_window: 20\n' > bad.yaml
expect_fast 2 "--slip-window must be in \[0, 10\] s" -- validate tilt-box --file bad.yaml
printf 'quick: maybe\n' > bad.yaml
expect_fast 2 "quick must be a boolean (true/false, yes/no, on/off, 1/0), got 'maybe'" -- validate all --file bad.yaml
printf 'bogus: 1\n' > bad.yaml
expect_fast 2 "unknown option '--bogus'" -- validate truck-static --file bad.yaml
printf 'threads: 2\n' > bad.yaml
expect_fast 2 "unknown validation 'tilt'" -- validate tilt --file bad.yaml
expect_fast 3 "inputs/missing.yaml" -- validate truck-static --file inputs/missing.yaml
expect_fast 2 "unknown option '-x'" -- validate -x
# render-bag (catkin builds only) and sweep-task: positional arguments.
if "$BIN" render-bag --help >/dev/null 2>&1; then
  expect_fast 2 "no bag given" -- render-bag --out o
  expect_fast 2 "unexpected argument 'b.bag'" -- render-bag a.bag b.bag --out o
  expect_fast 2 "unknown option '--bogus'" -- render-bag a.bag --bogus 1 --out o
fi
expect_fast 2 "sweep-task needs a task list and an index" -- sweep-task a.tasks 1 2
expect_fast 2 "unknown option '--bogus'" -- sweep-task a.tasks --bogus 1
exit $fail
