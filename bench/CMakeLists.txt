# Google Benchmark throughput benchmarks (items = particle-steps). See bench/scaling.sh.
add_executable(bench_dem bench_dem.cpp)
target_link_libraries(bench_dem PRIVATE ${CAKEFLOW_LIBS} benchmark::benchmark)
target_compile_definitions(bench_dem PRIVATE CAKEFLOW_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                                             CAKEFLOW_BENCH_DIR="${CMAKE_BINARY_DIR}/bench_data")

# Pressure CG: matrix-free PCG vs Eigen::ConjugateGradient, plus a STREAM triad (issue 3).
add_executable(bench_fluid bench_fluid.cpp)
target_link_libraries(bench_fluid PRIVATE ${CAKEFLOW_LIBS} benchmark::benchmark)
target_include_directories(bench_fluid PRIVATE ${CMAKE_SOURCE_DIR}/tests)
target_compile_options(bench_fluid PRIVATE ${CAKEFLOW_WARNINGS})

# Coupled DEM-CFD sedimentation step and the 29-point deposition kernels (issue 4).
add_executable(bench_coupled bench_coupled.cpp)
target_link_libraries(bench_coupled PRIVATE ${CAKEFLOW_LIBS} benchmark::benchmark)
target_compile_definitions(bench_coupled PRIVATE CAKEFLOW_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
