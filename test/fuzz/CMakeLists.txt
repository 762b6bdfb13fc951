# libFuzzer targets (test/fuzz/README.md); BERM_SIM_FUZZ=ON with clang++.
# The libraries they read with are instrumented for coverage
# (-fsanitize=fuzzer-no-link, so libFuzzer sees which branches an input
# reaches); the targets link libFuzzer's main (-fsanitize=fuzzer).
# yaml-cpp, urdfdom, TinyXML and assimp are the system's, not instrumented.
target_compile_options(berm_sim_assets PRIVATE -fsanitize=fuzzer-no-link)

set(BERM_SIM_FUZZ_TARGETS fuzz_berm_file fuzz_truck_config fuzz_materials fuzz_psd fuzz_run_options fuzz_stl)
foreach(name ${BERM_SIM_FUZZ_TARGETS})
  add_executable(${name} ${name}.cpp)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer -Wall -Wextra -Wno-unused-parameter)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name} PRIVATE berm_sim_study)
  target_compile_definitions(${name} PRIVATE BERM_SIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()

# The options of run and sweep: their sources, built so that a usage error
# throws (cli.h) instead of exiting.
target_sources(fuzz_run_options PRIVATE ${PROJECT_SOURCE_DIR}/src/programs/run_command.cpp
                                        ${PROJECT_SOURCE_DIR}/src/programs/sweep_command.cpp)
target_include_directories(fuzz_run_options PRIVATE ${PROJECT_SOURCE_DIR}/src/programs)
target_compile_definitions(fuzz_run_options PRIVATE BERM_SIM_USAGE_ERRORS_THROW)
target_link_libraries(fuzz_run_options PRIVATE berm_sim_render)

add_custom_target(fuzz_targets DEPENDS ${BERM_SIM_FUZZ_TARGETS})
