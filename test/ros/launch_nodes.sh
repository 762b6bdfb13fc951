#!/usr/bin/env bash
# The launch files start what their args say (issue #29 item 5), checked with
# `roslaunch --nodes` (no master, nothing started): rviz:=true opens rviz unless
# headless (the default only without a DISPLAY), in the node's namespace, so
# the config's relative topics follow node_name; scenario.launch marks no node
# required; replay.launch runs robot_state_publisher only when asked, fed
# through tf_root_relay with the bag's /tf on tf_bag.
set -euo pipefail
export PATH=/usr/bin:$PATH
fail=0
nodes() { roslaunch --nodes berm_sim "$@" 2>&1 | sort | tr '\n' ' '; }
expect() {  # expect WHAT GOT
  if [ "$1" = "$2" ]; then echo "ok: $1"; else echo "FAILED: expected '$1', got '$2'"; fail=1; fi
}
expect "/berm_sim_node " "$(DISPLAY= nodes scenario.launch rviz:=true)"
expect "/berm_sim_node /berm_sim_node/rviz " "$(DISPLAY=:99 nodes scenario.launch rviz:=true)"
expect "/berm_sim_node " "$(DISPLAY=:99 nodes scenario.launch rviz:=true headless:=true)"
expect "/berm_sim_node " "$(DISPLAY=:99 nodes scenario.launch)"
expect "/other /other/rviz " "$(DISPLAY= nodes scenario.launch rviz:=true headless:=false node_name:=other)"
expect "/player " "$(nodes replay.launch bag:=/tmp/x.bag)"
expect "/player /robot_state_publisher /tf_root_relay " "$(nodes replay.launch bag:=/tmp/x.bag robot_state_publisher:=true)"
args=$(roslaunch --args /player berm_sim replay.launch bag:=/tmp/x.bag robot_state_publisher:=true 2>&1)
case "$args" in *"/tf:=tf_bag"*) echo "ok: the bag's /tf on tf_bag";; *) echo "FAILED: player args: $args"; fail=1;; esac
if grep -q 'required="true"' "$(dirname "$0")/../../launch/scenario.launch"; then
  echo "FAILED: scenario.launch marks a node required"; fail=1
else
  echo "ok: no required node in scenario.launch"
fi
exit $fail
