#!/bin/bash
# The run parameters' docs agree with their table (run_parameters.h, issue
# #31 item 4b): docs/cli.md's and docs/ros.md's generated tables are what
# `berm_sim help-params --markdown cli|ros` prints now, and launch/scenario.launch's
# arg defaults and config/berm_sim_node.yaml's values are the node's defaults.
#   param_docs.sh BERM_SIM SOURCE_DIR
# To update the docs: paste the command's output between the markers.
set -u
BIN=$1
SRC=$2
fail=0
for doc in cli ros; do
  file=$SRC/docs/$doc.md
  committed=$(sed -n "/^<!-- run-parameters $doc begin/,/^<!-- run-parameters $doc end -->/p" "$file" | sed '1d;$d')
  if [ -z "$committed" ]; then
    echo "FAIL: docs/$doc.md has no run-parameters $doc block"
    fail=1
    continue
  fi
  if ! diff <(printf '%s\n' "$committed") <("$BIN" help-params --markdown "$doc") >/tmp/param_docs_$$.diff; then
    echo "FAIL: docs/$doc.md's run parameters differ from 'berm_sim help-params --markdown $doc' (< doc, > table):"
    cat /tmp/param_docs_$$.diff
    fail=1
  else
    echo "ok: docs/$doc.md's run parameters are the table's"
  fi
  rm -f /tmp/param_docs_$$.diff
done
"$BIN" help-params --node-defaults | python3 -c '
import sys, xml.etree.ElementTree as ET, yaml
src = sys.argv[1]
args = {a.get("name"): a.get("default") for a in ET.parse(src + "/launch/scenario.launch").getroot().iter("arg")}
params = {}
for n in ET.parse(src + "/launch/scenario.launch").getroot().iter("node"):
    for p in n.iter("param"):
        params[p.get("name")] = p.get("value")
conf = yaml.safe_load(open(src + "/config/berm_sim_node.yaml"))
def same(a, b):
    try:
        return float(a) == float(b)
    except (TypeError, ValueError):
        return str(a) == str(b)
bad = 0
for line in sys.stdin:
    name, default, where = line.rstrip("\n").split("\t")
    if where == "launch":
        got, what = args.get(name), "launch/scenario.launch arg"
        if params.get(name) != "$(arg %s)" % name:
            print("FAIL: scenario.launch does not pass the arg %s to the node param %s" % (name, name))
            bad = 1
    else:
        got, what = conf.get(name), "config/berm_sim_node.yaml"
    if got is None or not same(got, default):
        print("FAIL: %s %s: default %r, the table: %r" % (what, name, got, default))
        bad = 1
    else:
        print("ok: %s %s = %s" % (what, name, default))
sys.exit(bad)
' "$SRC" || fail=1
exit $fail
