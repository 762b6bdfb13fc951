#!/bin/bash
# result.json records the impact rules a run used (docs/cli.md, "result.json"):
# `impacts` (--impacts onset|all, default onset) and `impact_joints`
# (--impact-joints free|held, default free), so that an ablation's result
# says which rule made it. Short runs on a one-particle berm.
#   run_records.sh BERM_SIM
set -u
BIN=$1
HERE=$(cd "$(dirname "$0")" && pwd)
. "$HERE/berm_fixture.sh"
one_berm_workspace berm_sim_records
fail=0
# check OUT IMPACTS JOINTS -- ARGS...: a run with ARGS records IMPACTS and JOINTS.
check() {
  local out=$1 want_impacts=$2 want_joints=$3
  shift 4
  if ! "$BIN" run --scenario S2 --berm-file inputs/one.berm --speed-kmh 5 --max-time 0.01 --threads 1 \
      --out "$out" "$@" >"$out.log" 2>&1; then
    echo "FAIL: run $* exited non-zero:"; cat "$out.log"; fail=1; return
  fi
  local got
  got=$(python3 -c "import json,sys; j=json.load(open(sys.argv[1])); print(j['impacts'], j['impact_joints'])" \
        "$out/result.json")
  if [ "$got" = "$want_impacts $want_joints" ]; then echo "ok: run $* -> impacts, impact_joints: $got"
  else echo "FAIL: run $* -> impacts, impact_joints: '$got', expected '$want_impacts $want_joints'"; fail=1; fi
}
check defaults onset free --
check ablation all held -- --impacts all --impact-joints held
exit $fail
