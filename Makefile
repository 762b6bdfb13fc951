# berm_sim: `make demo` runs the main job, `make test` runs every test.
# Each target installs what it needs (scripts/setup-deps) and configures first.
# Every recipe puts Debian's /usr/bin first: pyenv's python3 lacks catkin.
SHELL := /bin/bash
BUILD ?= build
JOBS  ?= 2
USR   := export PATH=/usr/bin:$$PATH;
ROS   := $(USR) [ ! -f $(BUILD)/devel/setup.bash ] || source $(BUILD)/devel/setup.bash;\
         export ROS_PACKAGE_PATH=$(CURDIR)$${ROS_PACKAGE_PATH:+:$$ROS_PACKAGE_PATH};
# With catkin the executables land in devel/lib/berm_sim/, without it in the build folder.
DEMO  := $$(ls $(BUILD)/devel/lib/berm_sim/berm_sim_core_demo 2>/dev/null || echo $(BUILD)/berm_sim_core_demo)
BERM_SIM := $$(ls $(BUILD)/devel/lib/berm_sim/berm_sim 2>/dev/null || echo $(BUILD)/berm_sim)

# The sanitizer and fuzz jobs' clang build (ASan + UBSan, libFuzzer; no catkin).
ASAN_BUILD ?= build-asan
FUZZ_SECONDS ?= 45
CCACHE := $(shell command -v ccache >/dev/null 2>&1 && echo -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)

.PHONY: deps configure build demo core-demo test sanitize fuzz asan-configure bench clean

deps:
	$(USR) scripts/setup-deps

configure: deps
	$(USR) cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release

build: configure
	$(USR) cmake --build $(BUILD) -j$(JOBS)

# The main job: the default scenario (S2 head-on, Tri H = 2 m, 30 km/h, coarse)
# through the ROS node, recording a bag; ARGS adds roslaunch args (name:=value).
demo: configure
	$(USR) cmake --build $(BUILD) -j$(JOBS) --target berm_sim_node berm_sim
	$(ROS) roslaunch berm_sim scenario.launch exit_when_done:=true record:=true render:=true threads:=$(JOBS) $(ARGS)

core-demo: configure
	$(USR) cmake --build $(BUILD) -j$(JOBS) --target berm_sim_core_demo
	$(ROS) $(DEMO)

# With catkin the test programs (gtest and rostest) are not part of `all`:
# catkin's `tests` target builds them; ctest runs each test case on its own,
# the rostests and the script tests (docs/workspace.md), its summary last.
# Then the sanitizer job and the fuzz job (issue #30), each with a summary line.
test: build
	$(USR) if [ -f $(BUILD)/devel/setup.bash ]; then cmake --build $(BUILD) -j$(JOBS) --target tests; fi
	$(ROS) ctest --test-dir $(BUILD) --output-on-failure --no-tests=error
	$(MAKE) --no-print-directory sanitize fuzz

asan-configure: deps
	$(USR) cmake -S . -B $(ASAN_BUILD) -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=Debug \
	  -DCMAKE_CXX_FLAGS_DEBUG="-O1 -g" -DBERM_SIM_SANITIZE=ON -DBERM_SIM_FUZZ=ON \
	  -DCMAKE_DISABLE_FIND_PACKAGE_catkin=ON $(CCACHE) >/dev/null

# The unit tests of core, assets and study under ASan + UBSan (scripts/sanitize).
sanitize: asan-configure
	$(USR) JOBS=$(JOBS) scripts/sanitize $(ASAN_BUILD)

# Each libFuzzer target of test/fuzz/ for FUZZ_SECONDS (scripts/fuzz).
fuzz: asan-configure
	$(USR) JOBS=$(JOBS) scripts/fuzz $(ASAN_BUILD) $(FUZZ_SECONDS)

bench:
	$(USR) scripts/bench $(ARGS)

clean:
	rm -rf $(BUILD) build-core $(ASAN_BUILD)
