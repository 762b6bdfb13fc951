cmake_minimum_required(VERSION 3.16)
project(berm_sim VERSION 0.1.0 LANGUAGES CXX)

# Layers, each a target that may use only the ones before it:
#   berm_sim_core   (Eigen + OpenMP only; builds without ROS)
#   berm_sim_assets, berm_sim_study, berm_sim_render, berm_sim_ros, programs
# The core builds and tests with plain CMake; catkin is used when present.

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
# Release unless a build type is given, for berm_sim only: in the cache when
# berm_sim is the top-level project, as a directory variable when it is one
# package of a catkin workspace (the workspace's other packages keep theirs).
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
  else()
    set(CMAKE_BUILD_TYPE Release)
    message(STATUS "berm_sim: no CMAKE_BUILD_TYPE given, building berm_sim (only) as Release")
  endif()
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG")
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O2 -g -DNDEBUG")

option(BERM_SIM_CORE_ONLY "Build only the physics core (no catkin, no ROS)" OFF)
option(BERM_SIM_NATIVE "Tune for the build machine's CPU (-march=native)" OFF)
if(BERM_SIM_NATIVE)
  add_compile_options(-march=native)
endif()

# Sanitizers (make sanitize): every target of this build with ASan and UBSan.
# Fuzzing (make fuzz): libFuzzer targets (test/fuzz/), clang only; implies
# the sanitizers. Both go in a build folder of their own (build-asan).
option(BERM_SIM_SANITIZE "Build with -fsanitize=address,undefined" OFF)
option(BERM_SIM_FUZZ "Build the libFuzzer targets of test/fuzz (clang++)" OFF)
if(BERM_SIM_FUZZ AND NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "BERM_SIM_FUZZ needs clang++ (-DCMAKE_CXX_COMPILER=clang++): libFuzzer is clang's")
endif()
if(BERM_SIM_SANITIZE OR BERM_SIM_FUZZ)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED COMPONENTS CXX)

if(NOT BERM_SIM_CORE_ONLY)
  find_package(catkin QUIET)
endif()
if(catkin_FOUND)
  # The ROS layer's packages and the node's messages (msg/, srv/).
  find_package(catkin REQUIRED COMPONENTS roscpp rosbag tf2_ros tf2_msgs std_msgs std_srvs geometry_msgs
               sensor_msgs visualization_msgs rosgraph_msgs image_transport message_generation
               nav_msgs diagnostic_msgs diagnostic_updater actionlib actionlib_msgs)
  add_message_files(DIRECTORY msg FILES WheelState.msg WheelStates.msg TruckCmd.msg SolverReport.msg RunResult.msg
                    NodeStatus.msg)
  add_service_files(DIRECTORY srv FILES RunScenario.srv Step.srv)
  add_action_files(DIRECTORY action FILES RunScenario.action)
  generate_messages(DEPENDENCIES std_msgs geometry_msgs actionlib_msgs)
  # What a downstream find_package(catkin REQUIRED COMPONENTS berm_sim) gets:
  # the libraries, the headers and those of the libraries they expose (Eigen,
  # yaml-cpp), from the devel or the install space.
  find_package(yaml-cpp REQUIRED)
  catkin_package(INCLUDE_DIRS include
                 LIBRARIES berm_sim_core berm_sim_assets berm_sim_study berm_sim_render berm_sim_ros
                 CATKIN_DEPENDS message_runtime roscpp rosbag tf2_ros tf2_msgs std_msgs std_srvs geometry_msgs
                                sensor_msgs visualization_msgs rosgraph_msgs image_transport
                                nav_msgs diagnostic_msgs diagnostic_updater actionlib actionlib_msgs
                 DEPENDS EIGEN3 YAML_CPP)
endif()

# ---------------------------------------------------------------- core ----
file(GLOB BERM_SIM_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/core/*.cpp)
add_library(berm_sim_core ${BERM_SIM_CORE_SOURCES})
target_include_directories(berm_sim_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(berm_sim_core PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX)
target_compile_options(berm_sim_core PRIVATE -Wall -Wextra -Wno-unused-parameter)
set_target_properties(berm_sim_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
# The PGS kernels are the hot loop: -O3 measured ~4 % faster there (bench_pile).
set_source_files_properties(src/core/solver_pgs.cpp PROPERTIES COMPILE_OPTIONS "$<$<CONFIG:Release>:-O3>")
# The batched kernel (solver_batch_kernel.inc, compiled into solver_batch.cpp
# for AVX2 and for the baseline): no FMA contraction, so both copies (and the
# scalar kernel) round alike.
set_source_files_properties(src/core/solver_batch.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off;-fno-math-errno;-Wno-psabi;$<$<CONFIG:Release>:-O3>")

# -------------------------------------------------------------- assets ----
# URDF (urdfdom), meshes (assimp) and YAML helpers on top of the core; no ROS
# headers. yaml-cpp is PUBLIC because yaml_util.h works on YAML::Node.
if(NOT BERM_SIM_CORE_ONLY)
  find_package(urdfdom REQUIRED)   # Debian: urdfdom::urdfdom_model, which pulls in TinyXML and console_bridge
  find_package(assimp REQUIRED)    # assimp::assimp
  find_package(yaml-cpp REQUIRED)  # yaml-cpp
  # nlohmann::json (header-only): the JSON berm_sim writes (json_line.h),
  # PUBLIC because json_line.h works on nlohmann::ordered_json.
  find_package(nlohmann_json 3.2 REQUIRED)  # nlohmann_json::nlohmann_json
  file(GLOB BERM_SIM_ASSETS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/assets/*.cpp)
  add_library(berm_sim_assets ${BERM_SIM_ASSETS_SOURCES})
  target_link_libraries(berm_sim_assets PUBLIC berm_sim_core yaml-cpp nlohmann_json::nlohmann_json
                        PRIVATE urdfdom::urdfdom_model assimp::assimp)
  target_compile_options(berm_sim_assets PRIVATE -Wall -Wextra -Wno-unused-parameter)
  set_target_properties(berm_sim_assets PROPERTIES POSITION_INDEPENDENT_CODE ON)

endif()

# --------------------------------------------------------------- study ----
# The truck, berms, scenarios and validations; the berm_sim command line.
if(NOT BERM_SIM_CORE_ONLY)
  file(GLOB BERM_SIM_STUDY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/study/*.cpp)
  add_library(berm_sim_study ${BERM_SIM_STUDY_SOURCES})
  target_link_libraries(berm_sim_study PUBLIC berm_sim_assets)
  target_compile_options(berm_sim_study PRIVATE -Wall -Wextra -Wno-unused-parameter)
  # Default data location (package://berm_sim/...) when ROS_PACKAGE_PATH has
  # none: an installed copy's share/berm_sim, else the source folder (on the
  # one file that uses it, so the other objects do not depend on the path).
  set_source_files_properties(src/study/package_files.cpp PROPERTIES
    COMPILE_DEFINITIONS "BERM_SIM_SOURCE_DIR=\"${CMAKE_CURRENT_SOURCE_DIR}\"")
  target_link_libraries(berm_sim_study PRIVATE ${CMAKE_DL_LIBS})
  set_target_properties(berm_sim_study PROPERTIES POSITION_INDEPENDENT_CODE ON)

endif()

# -------------------------------------------------------------- render ----
# Off-screen rendering through OSMesa (llvmpipe), PNG frames (libpng).
if(NOT BERM_SIM_CORE_ONLY)
  find_package(PNG REQUIRED)
  find_package(Freetype REQUIRED)
  find_library(OSMESA_LIBRARY OSMesa REQUIRED)
  file(GLOB BERM_SIM_RENDER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/render/*.cpp)
  add_library(berm_sim_render ${BERM_SIM_RENDER_SOURCES})
  target_link_libraries(berm_sim_render PUBLIC berm_sim_study PRIVATE ${OSMESA_LIBRARY} PNG::PNG Freetype::Freetype)
  target_compile_options(berm_sim_render PRIVATE -Wall -Wextra -Wno-unused-parameter)
  set_target_properties(berm_sim_render PROPERTIES POSITION_INDEPENDENT_CODE ON)
endif()

# Every program's main() first calls passiveOmpWait (OpenMP threads that
# wait sleep, unless the user sets OMP_WAIT_POLICY): src/programs/omp_wait_policy.h.
add_library(berm_sim_wait_policy OBJECT src/programs/omp_wait_policy.cpp)
target_include_directories(berm_sim_wait_policy INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/src/programs)
target_compile_options(berm_sim_wait_policy PRIVATE -Wall -Wextra)
function(berm_sim_wait_policy target)
  target_link_libraries(${target} PRIVATE berm_sim_wait_policy)
endfunction()

if(NOT BERM_SIM_CORE_ONLY)
  add_executable(berm_sim src/programs/berm_sim.cpp src/programs/run_command.cpp src/programs/sweep_command.cpp
    src/programs/help_params_command.cpp src/programs/validation_report.cpp)
  target_link_libraries(berm_sim PRIVATE berm_sim_render)
  berm_sim_wait_policy(berm_sim)
endif()

# ----------------------------------------------------------------- ros ----
# The roscpp adapter (no physics) and the node; only with catkin.
if(catkin_FOUND AND NOT BERM_SIM_CORE_ONLY)
  file(GLOB BERM_SIM_ROS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/ros/*.cpp)
  add_library(berm_sim_ros ${BERM_SIM_ROS_SOURCES})
  target_include_directories(berm_sim_ros PUBLIC ${CATKIN_DEVEL_PREFIX}/${CATKIN_GLOBAL_INCLUDE_DESTINATION}
                                                 ${catkin_INCLUDE_DIRS})
  target_link_libraries(berm_sim_ros PUBLIC berm_sim_render ${catkin_LIBRARIES})
  target_compile_options(berm_sim_ros PRIVATE -Wall -Wextra -Wno-unused-parameter)
  add_dependencies(berm_sim_ros ${PROJECT_NAME}_generate_messages_cpp)
  set_target_properties(berm_sim_ros PROPERTIES POSITION_INDEPENDENT_CODE ON)

  add_executable(berm_sim_node src/programs/berm_sim_node.cpp)
  target_link_libraries(berm_sim_node PRIVATE berm_sim_ros)
  berm_sim_wait_policy(berm_sim_node)
endif()

# ----------------------------------------------------------- programs ----
# With catkin the command line can also read bags (berm_sim render-bag).
if(catkin_FOUND AND NOT BERM_SIM_CORE_ONLY)
  target_sources(berm_sim PRIVATE src/programs/render_bag_command.cpp)
  target_link_libraries(berm_sim PRIVATE berm_sim_ros)
  target_compile_definitions(berm_sim PRIVATE BERM_SIM_WITH_ROSBAG)
endif()
add_executable(berm_sim_core_demo src/programs/core_demo.cpp)
target_link_libraries(berm_sim_core_demo PRIVATE berm_sim_core)
berm_sim_wait_policy(berm_sim_core_demo)

# -------------------------------------------------------------- bench ----
# Built by `all` when berm_sim is the top-level project; in a catkin
# workspace only on request (make bench_pile, or -DBERM_SIM_BENCH_IN_ALL=ON).
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  option(BERM_SIM_BENCH_IN_ALL "Build the benchmark programs (bench/) with the default target" ON)
else()
  option(BERM_SIM_BENCH_IN_ALL "Build the benchmark programs (bench/) with the default target" OFF)
endif()
file(GLOB BERM_SIM_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cpp)
foreach(src ${BERM_SIM_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  # bench_truck needs the truck (study layer), bench_render the renderer;
  # both are absent from core-only builds.
  if(name STREQUAL "bench_truck" OR name STREQUAL "bench_render")
    if(NOT BERM_SIM_CORE_ONLY)
      add_executable(${name} ${src})
      berm_sim_wait_policy(${name})
      if(name STREQUAL "bench_render")
        target_link_libraries(${name} PRIVATE berm_sim_render)
      else()
        target_link_libraries(${name} PRIVATE berm_sim_study)
      endif()
    endif()
    continue()
  endif()
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE berm_sim_core)
  berm_sim_wait_policy(${name})
endforeach()
if(NOT BERM_SIM_BENCH_IN_ALL)
  foreach(src ${BERM_SIM_BENCH_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    if(TARGET ${name})
      set_target_properties(${name} PROPERTIES EXCLUDE_FROM_ALL ON)
    endif()
  endforeach()
endif()

# ------------------------------------------------------------- install ----
# With catkin (catkin_make install, or make install in a catkin build): the
# programs in lib/berm_sim/ (where roslaunch and catkin look for them), the
# libraries and headers (what catkin_package() exports), and share/berm_sim/:
# package.xml (catkin), LICENSE, launch/, config/ (with the rviz config),
# urdf/, meshes/ and the chart scripts the command line runs. catkin installs
# the messages and services itself. The installed programs and libraries find
# each other through a relative RPATH, and the data in share/berm_sim through
# ROS_PACKAGE_PATH (setup.bash) or, without it, beside the library
# (src/study/package_files.cpp).
if(catkin_FOUND AND NOT BERM_SIM_CORE_ONLY)
  set(BERM_SIM_LIBRARIES berm_sim_core berm_sim_assets berm_sim_study berm_sim_render berm_sim_ros)
  set_target_properties(${BERM_SIM_LIBRARIES} PROPERTIES INSTALL_RPATH "$ORIGIN")
  set_target_properties(berm_sim berm_sim_node berm_sim_core_demo PROPERTIES INSTALL_RPATH "$ORIGIN/..")
  install(TARGETS berm_sim berm_sim_node berm_sim_core_demo
          RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
  install(TARGETS ${BERM_SIM_LIBRARIES}
          ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
          LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
          RUNTIME DESTINATION ${CATKIN_GLOBAL_BIN_DESTINATION})
  install(DIRECTORY include/berm_sim/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
  install(DIRECTORY launch config urdf meshes DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
  install(FILES LICENSE DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
  # Users' scripts in lib/berm_sim/ beside the programs; the two chart
  # scripts also in share/berm_sim/scripts/, where `berm_sim sweep` and
  # `berm_sim validate all` look for them (package://berm_sim/scripts/...).
  catkin_install_python(PROGRAMS scripts/node_speed_sweep scripts/design_charts scripts/validation_charts
                        DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
  install(PROGRAMS scripts/design_charts scripts/validation_charts
          DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION}/scripts)
endif()

# -------------------------------------------------------------- tests ----
# With catkin, catkin's switch CATKIN_ENABLE_TESTING (catkin calls
# enable_testing()); the test programs are built by catkin's `tests` target,
# not by `all`, and `catkin_make run_tests` runs them (xunit results in
# test_results/berm_sim/). Without catkin, CTest's BUILD_TESTING.
# ctest runs each gtest case on its own (gtest_discover_tests).
if(catkin_FOUND)
  set(BERM_SIM_TESTING ${CATKIN_ENABLE_TESTING})
else()
  include(CTest)
  set(BERM_SIM_TESTING ${BUILD_TESTING})
endif()

# A gtest program; with catkin also a run_tests target as catkin_add_gtest()
# makes, but without catkin's second ctest entry for the whole program.
function(berm_sim_add_gtest name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE GTest::gtest GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
  if(NOT catkin_FOUND)
    return()
  endif()
  set_target_properties(${name} PROPERTIES EXCLUDE_FROM_ALL ON)
  add_dependencies(tests ${name})
  set(project run_tests_${PROJECT_NAME})
  if(NOT TARGET ${project})
    add_custom_target(${project})
    add_custom_target(_${project})
    add_dependencies(run_tests _${project})
  endif()
  if(NOT TARGET ${project}_gtest)
    add_custom_target(${project}_gtest)
    add_dependencies(${project} ${project}_gtest)
    add_custom_target(_${project}_gtest)
    add_dependencies(_${project} _${project}_gtest)
  endif()
  if(NOT TARGET clean_test_results_${PROJECT_NAME})
    add_custom_target(clean_test_results_${PROJECT_NAME}
      COMMAND ${PYTHON_EXECUTABLE} "${catkin_EXTRAS_DIR}/test/remove_test_results.py"
              "${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}" VERBATIM)
  endif()
  set(results ${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/gtest-${name}.xml)
  set(cmd ${CATKIN_ENV} ${PYTHON_EXECUTABLE} ${catkin_EXTRAS_DIR}/test/run_tests.py ${results}
          "$<TARGET_FILE:${name}> --gtest_output=xml:${results}")
  add_custom_target(${project}_gtest_${name} COMMAND ${cmd} VERBATIM)
  add_dependencies(${project}_gtest_${name} ${name})
  add_dependencies(${project}_gtest ${project}_gtest_${name})
  add_custom_target(_${project}_gtest_${name} COMMAND ${cmd} VERBATIM)
  add_dependencies(_${project}_gtest_${name} clean_test_results_${PROJECT_NAME} tests ${name})
  add_dependencies(_${project}_gtest _${project}_gtest_${name})
endfunction()

if(BERM_SIM_TESTING)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  file(GLOB BERM_SIM_CORE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test/core/test_*.cpp)
  berm_sim_add_gtest(test_core ${BERM_SIM_CORE_TESTS})
  target_link_libraries(test_core PRIVATE berm_sim_core)
  target_compile_definitions(test_core PRIVATE
    BERM_SIM_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/test/data")
  # No function in src/ over 150 lines (issue #31), by pmccabe's count
  # (scripts/setup-deps tools); the script lists the offenders.
  add_test(NAME style.function_length COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/check-function-length)
  set_tests_properties(style.function_length PROPERTIES TIMEOUT 120)

  if(NOT BERM_SIM_CORE_ONLY)
    foreach(layer assets study render)
      file(GLOB tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test/${layer}/test_*.cpp)
      berm_sim_add_gtest(test_${layer} ${tests})
      target_link_libraries(test_${layer} PRIVATE berm_sim_${layer})
      target_compile_definitions(test_${layer} PRIVATE
        BERM_SIM_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/test/data"
        BERM_SIM_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
    endforeach()
    # The ROS node under rostest (its own roscore); built by catkin's `tests` target.
    if(catkin_FOUND)
      find_package(rostest REQUIRED)
      add_rostest_gtest(test_berm_sim_node test/ros/node.test test/ros/test_node.cpp)
      target_link_libraries(test_berm_sim_node berm_sim_ros ${catkin_LIBRARIES})
      add_dependencies(test_berm_sim_node berm_sim_node)
      add_rostest_gtest(test_berm_sim_node_run test/ros/node_run.test test/ros/test_node_run.cpp)
      target_link_libraries(test_berm_sim_node_run berm_sim_ros ${catkin_LIBRARIES})
      target_compile_definitions(test_berm_sim_node_run PRIVATE BERM_SIM_CLI="$<TARGET_FILE:berm_sim>")
      add_dependencies(test_berm_sim_node_run berm_sim_node berm_sim)
      # Issue #29: scenario.launch itself, the action, diagnostics; issue #30: SIGINT during generation.
      add_rostest_gtest(test_berm_sim_launch test/ros/launch.test test/ros/test_launch.cpp)
      target_link_libraries(test_berm_sim_launch berm_sim_ros ${catkin_LIBRARIES})
      add_dependencies(test_berm_sim_launch berm_sim_node)
      add_rostest_gtest(test_berm_sim_node_sigint test/ros/sigint.test test/ros/test_node_sigint.cpp)
      target_link_libraries(test_berm_sim_node_sigint berm_sim_ros ${catkin_LIBRARIES})
      add_dependencies(test_berm_sim_node_sigint berm_sim_node)
      add_rostest_gtest(test_berm_sim_replay test/ros/replay.test test/ros/test_replay.cpp)
      target_link_libraries(test_berm_sim_replay berm_sim_ros ${catkin_LIBRARIES})
      add_dependencies(test_berm_sim_replay berm_sim_node)
      # The node's parameters against the run parameters' table (no roscore).
      berm_sim_add_gtest(test_ros_params test/ros/test_node_params.cpp)
      target_link_libraries(test_ros_params PRIVATE berm_sim_ros)
      add_test(NAME ros.launch_nodes COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test/ros/launch_nodes.sh)
      set_tests_properties(ros.launch_nodes PROPERTIES TIMEOUT 120)
    endif()
    # The command line refuses bad input with status 2 and writes nothing.
    add_test(NAME cli.run_errors COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test/cli/run_errors.sh $<TARGET_FILE:berm_sim>)
    add_test(NAME cli.wait_policy COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test/cli/wait_policy.sh $<TARGET_FILE:berm_sim>)
    add_test(NAME cli.run_records COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test/cli/run_records.sh $<TARGET_FILE:berm_sim>)
    set_tests_properties(cli.run_errors PROPERTIES TIMEOUT 120)
    # The docs' tables of the run parameters and the launch defaults are their table's (issue #31).
    add_test(NAME docs.run_parameters
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test/cli/param_docs.sh $<TARGET_FILE:berm_sim> ${CMAKE_CURRENT_SOURCE_DIR})
    set_tests_properties(docs.run_parameters PROPERTIES TIMEOUT 60)
    # A sweep as Slurm job arrays on a single-node Slurm the test starts itself.
    add_test(NAME cluster.slurm_sweep
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test/cluster/slurm_sweep.sh $<TARGET_FILE:berm_sim> ${CMAKE_CURRENT_SOURCE_DIR})
    set_tests_properties(cluster.slurm_sweep PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77)
    # The package as a ROS user gets it: a fresh catkin workspace, catkin_make
    # install, roslaunch from the install space (skipped without catkin).
    add_test(NAME install.catkin_workspace
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test/install/catkin_workspace.sh
                     ${CMAKE_CURRENT_SOURCE_DIR} $<BOOL:${catkin_FOUND}>)
    set_tests_properties(install.catkin_workspace PROPERTIES TIMEOUT 1500 SKIP_RETURN_CODE 77)
  endif()
endif()

# --------------------------------------------------------------- fuzz ----
if(BERM_SIM_FUZZ AND NOT BERM_SIM_CORE_ONLY)
  add_subdirectory(test/fuzz)
endif()
