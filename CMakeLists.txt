cmake_minimum_required(VERSION 3.22)
project(cakeflow VERSION 0.1.0 LANGUAGES C CXX)

# ---- options ---------------------------------------------------------------------------------
option(CAKEFLOW_ENABLE_TESTS "Build the GoogleTest unit and validation tests" ON)
option(CAKEFLOW_ENABLE_BENCH "Build the Google Benchmark throughput benchmarks" ON)
option(CAKEFLOW_FUZZ "Build the libFuzzer harnesses (clang; see docs/testing.md)" OFF)
set(CAKEFLOW_OFFLOAD "none" CACHE STRING "OpenMP target offload: none | nvptx | virtual")
set_property(CACHE CAKEFLOW_OFFLOAD PROPERTY STRINGS none nvptx virtual)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# ---- dependencies (Debian packages; see ./setup) -----------------------------------------------
find_package(OpenMP REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(CLI11 REQUIRED)
find_path(TOML11_INCLUDE_DIR toml.hpp REQUIRED)
find_package(ZLIB REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
if(CAKEFLOW_ENABLE_TESTS)
  find_package(GTest REQUIRED)
endif()
if(CAKEFLOW_ENABLE_BENCH)
  find_package(benchmark REQUIRED)
endif()

include(FeatureSummary)
add_feature_info(tests CAKEFLOW_ENABLE_TESTS "GoogleTest unit/validation tests")
add_feature_info(bench CAKEFLOW_ENABLE_BENCH "Google Benchmark throughput benchmarks")

if(CAKEFLOW_OFFLOAD STREQUAL "nvptx")
  set(CAKEFLOW_OFFLOAD_FLAG 1)
  set(CAKEFLOW_OFFLOAD_FLAGS -foffload=nvptx-none "-foffload-options=nvptx-none=-misa=sm_80 -lm"
      -fcf-protection=none -fno-stack-protector)
elseif(CAKEFLOW_OFFLOAD STREQUAL "virtual")
  # clang's x86_64 offload plugin: a device on the host CPU whose memory is separate from the
  # host's (a missing map clause or a stale host copy gives a wrong result, as on a GPU).
  set(CAKEFLOW_OFFLOAD_FLAG 1)
  set(CAKEFLOW_OFFLOAD_FLAGS -fopenmp-targets=x86_64-pc-linux-gnu)
else()
  set(CAKEFLOW_OFFLOAD_FLAG 0)
  set(CAKEFLOW_OFFLOAD_FLAGS)
endif()
configure_file(include/cakeflow/config.hpp.in ${CMAKE_BINARY_DIR}/include/cakeflow/config.hpp @ONLY)

set(CAKEFLOW_WARNINGS -Wall -Wextra -Wno-unknown-pragmas)

# Fuzzing (preset `fuzz`, clang): every object is instrumented for coverage and the sanitizers; the
# harnesses link libFuzzer's main (tests/fuzz/).
if(CAKEFLOW_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "CAKEFLOW_FUZZ needs clang (cmake --preset fuzz uses clang++-14)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined -g
                      -fsanitize-coverage-ignorelist=${CMAKE_SOURCE_DIR}/tests/fuzz/coverage_ignore.txt)
  add_link_options(-fsanitize=address,undefined)
endif()

# ---- kernels: OpenMP loops, no I/O -------------------------------------------------------------
# Object libraries: GCC's offload linker must see the objects' offload sections directly (from a
# static archive the offload tables come out empty and the link fails).
add_library(cakeflow_kernels OBJECT
  kernels/binning.cpp
  kernels/contact_pass.cpp
  kernels/contact_list.cpp
  kernels/drag.cpp
  kernels/fluid_predictor.cpp
  kernels/fluid_poisson.cpp
  kernels/fluid_multigrid.cpp
  kernels/pressure_cg.cpp
  kernels/voidfraction.cpp
  kernels/integrate.cpp
  kernels/rigid_body.cpp
  kernels/drag_bodies.cpp)
target_include_directories(cakeflow_kernels PUBLIC ${CMAKE_SOURCE_DIR}/include
                                                   ${CMAKE_BINARY_DIR}/include)
target_link_libraries(cakeflow_kernels PUBLIC OpenMP::OpenMP_CXX)
# -fno-math-errno: sqrt compiles to one instruction (no errno branch); results are unchanged.
target_compile_options(cakeflow_kernels PUBLIC ${CAKEFLOW_OFFLOAD_FLAGS} PRIVATE ${CAKEFLOW_WARNINGS} -fno-math-errno)
# The one-pass CG recomputes a neighbouring slab's boundary planes with the owner's arithmetic; no
# multiply-add contraction there, so both evaluations round alike on any target.
set_source_files_properties(kernels/pressure_cg.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
# The contact law runs in SIMD lanes (target_clones) and in scalar code (walls, the tail of a run):
# no contraction, so a pair's forces round alike wherever it is evaluated. -fno-trapping-math lets
# the vectorizer evaluate both sides of the law's selects; no result changes.
# contact_list.cpp was split from the same file (the near list runs the same pair geometry) and
# keeps its options.
set_source_files_properties(kernels/contact_pass.cpp kernels/contact_list.cpp PROPERTIES
                            COMPILE_OPTIONS "-ffp-contract=off;-fno-trapping-math")
# -fopenmp at link time brings in the offload tables (crtoffloadbegin/end).
target_link_options(cakeflow_kernels PUBLIC ${CAKEFLOW_OFFLOAD_FLAGS} $<$<BOOL:${CAKEFLOW_OFFLOAD_FLAG}>:-fopenmp>)

# ---- host: time loop, case files, I/O, CLI -----------------------------------------------------
add_library(cakeflow_host OBJECT
  host/particles.cpp
  host/dem.cpp
  host/clump_properties.cpp
  host/body_coupling.cpp
  host/fluid.cpp
  host/projection.cpp
  host/coupling.cpp
  host/case.cpp
  host/materials.cpp
  host/insertion.cpp
  host/preflight.cpp
  host/output.cpp
  host/restart.cpp
  host/progress.cpp
  host/experiment_collision.cpp
  host/experiment_packing.cpp
  host/experiment_fixed_bed.cpp
  host/experiment_settling.cpp
  host/experiment_collision_liquid.cpp
  host/experiment_suspension.cpp
  host/experiment_consolidation.cpp
  host/packing_metrics.cpp
  host/peer_dump.cpp
  host/plot.cpp
  host/calibrate.cpp
  host/calibrate_runner.cpp
  host/calibrate_report.cpp
  host/calibrate_data.cpp
  host/calibrate_effects.cpp
  host/calibrate_stats.cpp
  host/simulation.cpp
  host/guards.cpp
  host/run.cpp
  host/sweep.cpp)
target_include_directories(cakeflow_host PUBLIC ${CMAKE_SOURCE_DIR}/host ${TOML11_INCLUDE_DIR}
                                                ${HDF5_INCLUDE_DIRS})
target_link_libraries(cakeflow_host PUBLIC cakeflow_kernels Eigen3::Eigen ${HDF5_C_LIBRARIES}
                                           ZLIB::ZLIB nlohmann_json::nlohmann_json)
target_compile_definitions(cakeflow_host PUBLIC ${HDF5_DEFINITIONS})
target_compile_options(cakeflow_host PRIVATE ${CAKEFLOW_WARNINGS})
# calibrate resolves a dataset's project case name (cases/NAME.toml) also from the source tree.
set_source_files_properties(host/calibrate_data.cpp PROPERTIES
                            COMPILE_DEFINITIONS "CAKEFLOW_SOURCE_DIR=\"${CMAKE_SOURCE_DIR}\"")
# Figures are drawn by host/plot_figure.py (matplotlib): copied next to the executables, where
# plot.cpp looks first, with the source tree's copy as the fallback.
configure_file(host/plot_figure.py ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/plot_figure.py COPYONLY)
set_source_files_properties(host/plot.cpp PROPERTIES COMPILE_DEFINITIONS
                            "CAKEFLOW_PLOT_SCRIPT_SOURCE=\"${CMAKE_SOURCE_DIR}/host/plot_figure.py\"")

# What every executable links: the object libraries (objects do not propagate transitively).
set(CAKEFLOW_LIBS cakeflow_host cakeflow_kernels)

add_executable(cakeflow host/main.cpp)
target_link_libraries(cakeflow PRIVATE ${CAKEFLOW_LIBS} CLI11::CLI11)
target_compile_options(cakeflow PRIVATE ${CAKEFLOW_WARNINGS})

# ---- formatting: clang-format over the project's C++ sources (.clang-format) -----------------
find_program(CLANG_FORMAT_EXE NAMES clang-format clang-format-14)
if(CLANG_FORMAT_EXE)
  file(GLOB_RECURSE CAKEFLOW_FORMAT_FILES CONFIGURE_DEPENDS
       ${CMAKE_SOURCE_DIR}/include/*.hpp ${CMAKE_SOURCE_DIR}/kernels/*.cpp
       ${CMAKE_SOURCE_DIR}/kernels/*.hpp ${CMAKE_SOURCE_DIR}/host/*.cpp
       ${CMAKE_SOURCE_DIR}/host/*.hpp ${CMAKE_SOURCE_DIR}/tests/*.cpp
       ${CMAKE_SOURCE_DIR}/tests/*.hpp ${CMAKE_SOURCE_DIR}/bench/*.cpp
       ${CMAKE_SOURCE_DIR}/bench/*.hpp)
  add_custom_target(format
    COMMAND ${CLANG_FORMAT_EXE} -i ${CAKEFLOW_FORMAT_FILES}
    WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
    COMMENT "clang-format -i over the C++ sources" VERBATIM)
  add_custom_target(format-check
    COMMAND ${CLANG_FORMAT_EXE} --dry-run --Werror ${CAKEFLOW_FORMAT_FILES}
    WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
    COMMENT "clang-format --dry-run --Werror over the C++ sources" VERBATIM)
else()
  message(STATUS "clang-format not found: no format / format-check targets")
endif()

# ---- tests and benchmarks ----------------------------------------------------------------------
if(CAKEFLOW_ENABLE_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(CAKEFLOW_ENABLE_BENCH)
  add_subdirectory(bench)
endif()
if(CAKEFLOW_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

feature_summary(WHAT ENABLED_FEATURES DISABLED_FEATURES)
