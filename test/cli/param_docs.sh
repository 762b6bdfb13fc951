#!/bin/bash
# The run parameters' docs agree with their table (run_parameters.h, issue
# #31 item 4b): docs/cli.md's and docs/ros.md's generated tables are what
# `berm_sim help-params --markdown cli|ros` prints now, launch/scenario.launch's
# arg defaults and config/berm_sim_node.yaml's values are the node's defaults,
# the launch's args of the run parameters have the doc strings of
# `berm_sim help-params --launch-args`, `berm_sim run --help` and
# `berm_sim sweep --help` have the option lines of `help-params --options
# run|sweep`, and no comment in msg/, srv/, action/ restates a run
# parameter's range (docs/ros.md states them).
#   param_docs.sh BERM_SIM SOURCE_DIR
# To update the docs: paste the command's output between the markers (the
# launch: replace the run parameters' <arg> lines by --launch-args's).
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
for cmd in run sweep; do
  "$BIN" help-params --options $cmd | python3 -c '
import sys
cmd, help_text = sys.argv[1], sys.argv[2]
blocks, bad = [], 0
for line in sys.stdin:
    if line.startswith("  -") or not blocks:
        blocks.append(line)
    else:
        blocks[-1] += line
for b in blocks:
    if b not in help_text:
        print("FAIL: berm_sim %s --help lacks the table'"'"'s lines of %s:\n%s" % (cmd, b.split()[0], b), end="")
        bad = 1
if not bad:
    print("ok: berm_sim %s --help has the table'"'"'s lines of its %d options" % (cmd, len(blocks)))
sys.exit(bad)
' $cmd "$("$BIN" $cmd --help)" || fail=1
done
"$BIN" help-params --launch-args | python3 -c '
import sys, xml.etree.ElementTree as ET
src = sys.argv[1]
want = ET.fromstring("<launch>" + sys.stdin.read() + "</launch>")
have = {a.get("name"): a for a in ET.parse(src + "/launch/scenario.launch").getroot().iter("arg")}
bad = 0
for w in want.iter("arg"):
    name = w.get("name")
    h = have.get(name)
    if h is None:
        print("FAIL: launch/scenario.launch has no arg %s" % name)
        bad = 1
    elif h.get("doc") != w.get("doc"):
        print("FAIL: launch/scenario.launch arg %s: doc %r, the table (help-params --launch-args): %r"
              % (name, h.get("doc"), w.get("doc")))
        bad = 1
    else:
        print("ok: launch/scenario.launch arg %s doc is the table'"'"'s" % name)
sys.exit(bad)
' "$SRC" || fail=1
"$BIN" help-params --node-defaults | python3 -c '
import sys, re, glob
src = sys.argv[1]
names = {line.split("\t")[0] for line in sys.stdin}
interval = re.compile(r"[\[(]\s*[-+]?[0-9.e]+\s*,\s*[-+]?[0-9.e]+\s*[\])]")
bad = 0
for f in sorted(glob.glob(src + "/msg/*.msg") + glob.glob(src + "/srv/*.srv") + glob.glob(src + "/action/*.action")):
    for n, line in enumerate(open(f), 1):
        code, _, comment = line.partition("#")
        field = code.split()
        if len(field) >= 2 and field[1] in names and interval.search(comment):
            print("FAIL: %s:%d: the comment of %s states a range; refer to docs/ros.md (the table'"'"'s)"
                  % (f[len(src) + 1:], n, field[1]))
            bad = 1
if not bad:
    print("ok: no msg/srv/action comment restates a run parameter'"'"'s range")
sys.exit(bad)
' "$SRC" || fail=1
exit $fail
