#!/bin/bash
# berm_sim as a ROS user gets it (issue #29): the package in a fresh catkin
# workspace, installed, and used from the install space alone.
#
#   catkin_workspace.sh SOURCE_DIR CATKIN_FOUND
#
# 1. WS=$(mktemp -d): WS/src/berm_sim is a copy of SOURCE_DIR (its git files),
#    WS/src/berm_sim_user a small downstream package (written here) that does
#    find_package(catkin REQUIRED COMPONENTS berm_sim) and links its libraries;
#    `catkin_make install -j2` (tests off, no build type given, ccache when
#    installed);
# 2. berm_sim was built Release (its default) and berm_sim_user was not (the
#    build type does not leak to the workspace's other packages); the install
#    space has the programs, libraries, headers, messages, launch/, config/,
#    urdf/, meshes/ and scripts;
# 3. WS/src, WS/build and WS/devel are removed; with WS/install/setup.bash
#    sourced, from another folder: rospack finds berm_sim in
#    WS/install/share/berm_sim; `roslaunch berm_sim scenario.launch` (a short
#    run) prints the result JSON and the node ends cleanly (exit status 0);
#    the installed command line and berm_sim_user find the package's data
#    in WS/install/share/berm_sim, also without ROS_PACKAGE_PATH;
# 4. berm_sim_user builds in a second workspace against the install space.
#
# Exit 77 (skipped, ctest's SKIP_RETURN_CODE) when catkin is not available
# (CATKIN_FOUND false: a plain-CMake build, or no catkin_make). Removes the
# workspace at the end (kept with BERM_SIM_KEEP_WS=1).
set -u
export PATH=/usr/bin:$PATH
# A user's fresh shell: nothing of the calling build's devel space (make test
# sources build/devel/setup.bash), so that only the new workspace is seen.
unset CMAKE_PREFIX_PATH ROS_PACKAGE_PATH LD_LIBRARY_PATH PYTHONPATH PKG_CONFIG_PATH ROS_ROOT ROS_ETC_DIR \
  ROS_MASTER_URI ROS_DISTRO ROS_VERSION ROS_PYTHON_VERSION ROSLISP_PACKAGE_DIRECTORIES
SRC=$(cd "$1" && pwd)
CATKIN_FOUND=${2:-1}
if [ "$CATKIN_FOUND" != 1 ] || ! command -v catkin_make >/dev/null || ! command -v roslaunch >/dev/null; then
  echo "catkin_workspace: skipped: needs catkin (catkin_make, roslaunch): scripts/setup-deps ros"
  exit 77
fi

WS=$(mktemp -d /tmp/berm_sim_ws_XXXXXX)
LAUNCH_PID=
cleanup() {
  [ -z "$LAUNCH_PID" ] || kill -INT "$LAUNCH_PID" 2>/dev/null
  if [ "${BERM_SIM_KEEP_WS:-0}" = 1 ]; then echo "catkin_workspace: kept $WS"; else rm -rf "$WS"; fi
}
trap cleanup EXIT
trap 'exit 1' INT TERM
fail=0
check() {  # check DESCRIPTION COMMAND...
  local what=$1
  shift
  if "$@"; then echo "ok: $what"; else echo "FAIL: $what"; fail=1; fi
}
die() {
  echo "FAIL: $1"
  [ $# -lt 2 ] || { echo "--- last lines of $2:"; tail -n "${3:-40}" "$2"; }
  exit 1
}
t0=$(date +%s)
elapsed() { echo "$(($(date +%s) - t0)) s"; }

# ------------------------------------------------------------------ 1 ----
mkdir -p "$WS/src/berm_sim" "$WS/run"
if git -C "$SRC" rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  # The tracked and the new (not ignored) files, as they are in the tree.
  (cd "$SRC" && git ls-files -z --cached --others --exclude-standard |
     while IFS= read -r -d '' f; do [ -e "$f" ] && printf '%s\0' "$f"; done |
     tar --null -T - -cf -) | tar -C "$WS/src/berm_sim" -xf - || die "copying $SRC"
else
  tar -C "$SRC" --exclude=./.git --exclude='./build*' --exclude=./devel --exclude=./install -cf - . |
    tar -C "$WS/src/berm_sim" -xf - || die "copying $SRC"
fi

# A downstream package: berm_sim's headers (Eigen and yaml-cpp in them) and
# libraries; prints where package://berm_sim/config/truck.yaml resolves.
write_user_package() {  # write_user_package DIR
  mkdir -p "$1/src"
  cat >"$1/package.xml" <<'EOF'
<?xml version="1.0"?>
<package format="3">
  <name>berm_sim_user</name>
  <version>0.0.0</version>
  <description>berm_sim's workspace test: a package using berm_sim.</description>
  <maintainer email="nobody@example.com">berm_sim developers</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <depend>berm_sim</depend>
</package>
EOF
  cat >"$1/CMakeLists.txt" <<'EOF'
cmake_minimum_required(VERSION 3.16)
project(berm_sim_user CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(catkin REQUIRED COMPONENTS berm_sim)
catkin_package()
include_directories(${catkin_INCLUDE_DIRS})
add_executable(berm_sim_user src/berm_sim_user.cpp)
target_link_libraries(berm_sim_user ${catkin_LIBRARIES})
EOF
  cat >"$1/src/berm_sim_user.cpp" <<'EOF'
#include <cstdio>

#include "berm_sim/assets/yaml_util.h"
#include "berm_sim/core/math.h"
#include "berm_sim/study/package_files.h"

int main() {
  const berm_sim::Vec3 g(0.0, 0.0, -9.81);
  std::printf("%s %.2f\n", berm_sim::packageFile("config/truck.yaml", "the truck configuration").c_str(), g.norm());
  return 0;
}
EOF
}
write_user_package "$WS/src/berm_sim_user"

CMAKE_ARGS=(-DCATKIN_ENABLE_TESTING=OFF)
if command -v ccache >/dev/null; then
  # Paths relative to the workspace: the next run's workspace hits the cache.
  export CCACHE_BASEDIR=$WS
  CMAKE_ARGS+=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
fi
echo "catkin_workspace: catkin_make install in $WS ($(elapsed))"
(cd "$WS" && catkin_make install -j2 --cmake-args "${CMAKE_ARGS[@]}") >"$WS/catkin_make.log" 2>&1 ||
  die "catkin_make install" "$WS/catkin_make.log"
grep -E '^-- (~~  |Install configuration|Using CATKIN_ENABLE_TESTING)|berm_sim: |^\[100%\]|Built target berm_sim(_node|_user)?$' \
  "$WS/catkin_make.log" | sort -u | head -n 20
echo "catkin_workspace: built and installed ($(elapsed))"

# ------------------------------------------------------------------ 2 ----
flags_have() {  # flags_have PACKAGE TARGET PATTERN
  grep -q -- "$3" "$WS/build/$1/CMakeFiles/$2.dir/flags.make"
}
check "berm_sim is built Release by default (-O2)" flags_have berm_sim berm_sim_core '^CXX_FLAGS = .*-O2'
check "the other package keeps the workspace's (empty) build type" \
  bash -c "! grep -q -- '^CXX_FLAGS = .*-O' '$WS/build/berm_sim_user/CMakeFiles/berm_sim_user.dir/flags.make' &&
           grep -q '^CMAKE_BUILD_TYPE:STRING=\$' '$WS/build/CMakeCache.txt'"
I=$WS/install
check "programs in lib/berm_sim/" test -x "$I/lib/berm_sim/berm_sim" -a -x "$I/lib/berm_sim/berm_sim_node" \
  -a -x "$I/lib/berm_sim/berm_sim_core_demo"
check "scripts in lib/berm_sim/ and share/berm_sim/scripts/" test -x "$I/lib/berm_sim/node_speed_sweep" \
  -a -x "$I/lib/berm_sim/design_charts" -a -x "$I/share/berm_sim/scripts/design_charts" \
  -a -x "$I/share/berm_sim/scripts/validation_charts"
missing_libs=$(for l in core assets study render ros; do [ -e "$I/lib/libberm_sim_$l.so" ] || echo "$l"; done)
check "libraries in lib/" test -z "$missing_libs"
check "headers in include/berm_sim/" test -f "$I/include/berm_sim/study/package_files.h" -a \
  -f "$I/include/berm_sim/core/math.h"
missing_msgs=$(for m in "$SRC"/msg/*.msg "$SRC"/srv/*.srv "$SRC"/action/*.action; do
  [ -e "$m" ] || continue
  n=$(basename "${m%.*}")
  [ -e "$I/include/berm_sim/$n.h" ] || echo "$n"
done)
check "message headers in include/berm_sim/" test -z "$missing_msgs"
check "share/berm_sim: package.xml, LICENSE, launch, config, urdf, meshes, cmake config" \
  test -f "$I/share/berm_sim/package.xml" -a -f "$I/share/berm_sim/LICENSE" \
  -a -f "$I/share/berm_sim/launch/scenario.launch" -a -f "$I/share/berm_sim/config/berm_sim.rviz" \
  -a -f "$I/share/berm_sim/config/truck.yaml" -a -f "$I/share/berm_sim/urdf/cat797f.urdf" \
  -a -f "$I/share/berm_sim/meshes/cat797f_tyre.stl" -a -f "$I/share/berm_sim/cmake/berm_simConfig.cmake"

# ------------------------------------------------------------------ 3 ----
# Nothing of the sources or the build is left: all from the install space.
rm -rf "$WS/src" "$WS/build" "$WS/devel"
cd "$WS/run" || exit 1
export ROS_HOME=$WS/ros_home ROS_LOG_DIR=$WS/ros_home/log
unset ROS_PACKAGE_PATH ROS_MASTER_URI
set +u  # catkin's setup scripts use unset variables
# shellcheck disable=SC1091
source "$I/setup.bash"
set -u
check "rospack finds berm_sim in the install space" test "$(rospack find berm_sim)" = "$I/share/berm_sim"
check "the messages import in Python from the install space" \
  python3 -c "import berm_sim.msg, sys; sys.exit(not berm_sim.msg.__file__.startswith('$I/'))"

# A short run: a 5 m berm (the shortest the node takes; ~1,200 coarse particles),
# 5 km/h, 0.2 s simulated.
port=$((20000 + RANDOM % 20000))
export ROS_MASTER_URI=http://localhost:$port
echo "catkin_workspace: roslaunch berm_sim scenario.launch from $PWD, port $port ($(elapsed))"
timeout -k 20 600 roslaunch -p "$port" berm_sim scenario.launch length:=5 speed_kmh:=5 max_time:=0.2 \
  exit_when_done:=true threads:=2 out_dir:="$WS/run/out" >"$WS/roslaunch.log" 2>&1 &
LAUNCH_PID=$!
wait "$LAUNCH_PID"
rc=$?
LAUNCH_PID=
python3 - "$WS/roslaunch.log" >"$WS/result.json" <<'EOF'
import json, sys
for line in open(sys.argv[1], errors="replace"):
    line = line.strip()
    if line.startswith("{"):
        try:
            r = json.loads(line)
        except ValueError:
            continue
        if "end_reason" in r and r.get("length_m") == 5 and r.get("speed_kmh") == 5:
            print(line)
            break
EOF
grep -E 'berm_sim_node: (generating|S[1-4] run|run ended)|process has (finished|died)' "$WS/roslaunch.log" |
  sed -e 's/\x1b\[[0-9;]*m//g' -e 's/^/  /'
[ -s "$WS/result.json" ] && echo "  result: $(cut -c1-400 "$WS/result.json")"
check "roslaunch exited 0 (status $rc)" test "$rc" -eq 0
check "the result JSON was printed" test -s "$WS/result.json"
# roslaunch: "[berm_sim_node-2] process has finished cleanly", or for a
# required node "REQUIRED process [berm_sim_node-2] has died!" and that on the
# next line; an exit status other than 0 is "process has died [..., exit code N".
check "berm_sim_node finished cleanly (exit status 0)" \
  bash -c "grep -A1 -E 'berm_sim_node-[0-9]+\]( process has finished cleanly| has died!)' '$WS/roslaunch.log' |
           grep -q 'process has finished cleanly'"
check "no process died" bash -c "! grep -q 'process has died' '$WS/roslaunch.log'"
[ $fail -eq 0 ] || { echo "--- roslaunch output:"; tail -n 40 "$WS/roslaunch.log"; }
echo "catkin_workspace: run done ($(elapsed))"

# The installed programs find the data beside their library, without
# ROS_PACKAGE_PATH or LD_LIBRARY_PATH (relative RPATH).
truck_static() {
  env -u ROS_PACKAGE_PATH -u LD_LIBRARY_PATH "$I/lib/berm_sim/berm_sim" validate truck-static \
    >"$WS/truck_static.log" 2>&1 || { tail -n 20 "$WS/truck_static.log"; return 1; }
}
check "the installed berm_sim (validate truck-static) runs without ROS_PACKAGE_PATH and LD_LIBRARY_PATH" \
  truck_static

# ------------------------------------------------------------------ 4 ----
WS2=$WS/ws2
write_user_package "$WS2/src/berm_sim_user"
(cd "$WS2" && catkin_make -j2 --cmake-args "${CMAKE_ARGS[@]}") >"$WS/catkin_make_user.log" 2>&1 ||
  die "catkin_make of berm_sim_user against the install space" "$WS/catkin_make_user.log"
check "berm_sim_user found berm_sim in the install space" \
  grep -q "berm_sim_DIR:PATH=$I/share/berm_sim/cmake" "$WS2/build/CMakeCache.txt"
out=$("$WS2/devel/lib/berm_sim_user/berm_sim_user")
check "berm_sim_user resolves package://berm_sim/ in the install space ($out)" \
  test "$out" = "$I/share/berm_sim/config/truck.yaml 9.81"
out=$(env -u ROS_PACKAGE_PATH "$WS2/devel/lib/berm_sim_user/berm_sim_user")
check "... also without ROS_PACKAGE_PATH ($out)" test "$out" = "$I/share/berm_sim/config/truck.yaml 9.81"

echo "catkin_workspace: $([ $fail -eq 0 ] && echo passed || echo FAILED) in $(elapsed)"
exit $fail
