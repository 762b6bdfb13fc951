#!/bin/bash
# Every berm_sim program starts with OpenMP's passive wait policy unless the
# user set one (src/programs/omp_wait_policy.h): a short run on a
# one-particle berm records what it used in result.json's profile.
#   wait_policy.sh BERM_SIM
set -u
BIN=$1
HERE=$(cd "$(dirname "$0")" && pwd)
. "$HERE/berm_fixture.sh"
one_berm_workspace berm_sim_wait
fail=0
# check ENV_ASSIGNMENT EXPECTED: a run with that environment, its policy.
check() {
  local env_kv=$1 want=$2 out
  out="run_$want"
  if ! env -u OMP_WAIT_POLICY -u GOMP_SPINCOUNT $env_kv "$BIN" run --scenario S2 --berm-file inputs/one.berm \
      --speed-kmh 5 --max-time 0.01 --threads 2 --out "$out" >"$out.log" 2>&1; then
    echo "FAIL: run with '$env_kv' exited non-zero:"; cat "$out.log"; fail=1; return
  fi
  local got
  got=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['profile']['omp_wait_policy'])" "$out/result.json")
  if [ "$got" = "$want" ]; then echo "ok: '$env_kv' -> omp_wait_policy $got"
  else echo "FAIL: '$env_kv' -> omp_wait_policy '$got', expected '$want'"; fail=1; fi
}
check "X_UNSET=1" passive
# The profile's thread figures of that run: --threads 2 and a mean in [1, 2]
# (the governor may drop to one thread on this tiny scene).
if ! python3 - run_passive/result.json <<'PY'
import json, sys
p = json.load(open(sys.argv[1]))["profile"]
assert p["max_threads"] == 2, p
assert 1.0 <= p["mean_threads"] <= 2.0, p
print("ok: max_threads", p["max_threads"], "mean_threads", p["mean_threads"])
PY
then echo "FAIL: the profile's thread figures"; fail=1; fi
check "OMP_WAIT_POLICY=active" active
check "GOMP_SPINCOUNT=1000" "spincount 1000"
exit $fail
