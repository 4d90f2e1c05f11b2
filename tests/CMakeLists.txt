# Tests: GoogleTest executables registered with ctest under the labels
#   unit        seconds each (ctest -L unit)
#   validation  each < 3 min on 2 cores (ctest -L validation)
#   long        full studies, not run in CI (ctest -L long)
include(GoogleTest)

set(CAKEFLOW_SOURCE_DIR ${CMAKE_SOURCE_DIR})

# `cmake --build ... --target unit_tests`: the binary and every executable of `ctest -L unit`
# (.ci/run's offload-virtual step builds only these).
add_custom_target(unit_tests)
add_dependencies(unit_tests cakeflow)

# cakeflow_test(NAME LABEL src...): one GoogleTest executable, its tests discovered into ctest.
function(cakeflow_test name label)
  add_executable(${name} ${ARGN})
  if(label STREQUAL "unit")
    add_dependencies(unit_tests ${name})
  endif()
  target_link_libraries(${name} PRIVATE ${CAKEFLOW_LIBS} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    CAKEFLOW_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    CAKEFLOW_BINARY="$<TARGET_FILE:cakeflow>"
    CAKEFLOW_TEST_OUT="${CMAKE_CURRENT_BINARY_DIR}/out")
  add_dependencies(${name} cakeflow)
  gtest_discover_tests(${name} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60)
endfunction()

# cakeflow_driver(NAME src): a validation driver (a plain executable that runs cases and checks them).
function(cakeflow_driver name src)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE ${CAKEFLOW_LIBS})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE CAKEFLOW_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endfunction()

cakeflow_test(test_binning unit test_binning.cpp)
cakeflow_test(test_case unit test_case.cpp)
cakeflow_test(test_cli unit test_cli.cpp)
cakeflow_test(test_cli_inputs unit test_cli_inputs.cpp)
cakeflow_test(test_restart unit test_restart.cpp)
cakeflow_test(test_guards unit test_guards.cpp)
cakeflow_test(test_calibrate unit test_calibrate.cpp)
cakeflow_test(test_sweep unit test_sweep.cpp)
cakeflow_test(test_fuzz_regressions unit test_fuzz_regressions.cpp)
cakeflow_test(test_collision unit test_collision.cpp)
cakeflow_test(test_incline unit test_incline.cpp)
cakeflow_test(test_adhesion unit test_adhesion.cpp)
cakeflow_test(test_momentum unit test_momentum.cpp)
cakeflow_test(test_clump unit test_clump.cpp)
cakeflow_test(test_clump_packing unit test_clump_packing.cpp)
cakeflow_test(test_lu_wei_wei unit test_lu_wei_wei.cpp)
cakeflow_test(test_rigid_body unit test_rigid_body.cpp)
cakeflow_test(test_determinism unit test_determinism.cpp)
cakeflow_test(test_loop_split unit test_loop_split.cpp)
cakeflow_test(test_metrics unit test_metrics.cpp)
cakeflow_test(test_insertion unit test_insertion.cpp)
cakeflow_test(test_json unit test_json.cpp)
cakeflow_test(test_plot unit test_plot.cpp)
cakeflow_test(test_result_writer unit test_result_writer.cpp)
# The offload device path against the host path, bit for bit (issue 25): only where the device has
# a memory of its own that the test machine can run, clang 14's x86_64 device (offload-virtual).
if(CAKEFLOW_OFFLOAD STREQUAL "virtual")
  cakeflow_test(test_device unit test_device.cpp)
endif()
# bench/scaling.sh: its efficiency columns from a stand-in benchmark with known rates.
add_test(NAME ScalingTable.EfficienciesFromKnownRates
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/bench/scaling_table.sh ${CMAKE_SOURCE_DIR}/bench/scaling.sh
                 ${CMAKE_CURRENT_BINARY_DIR}/out/scaling_table)
set_tests_properties(ScalingTable.EfficienciesFromKnownRates PROPERTIES LABELS unit TIMEOUT 60)
# bench/gpu_check.sh with stand-ins for the bundle and the GPU: bad arguments, no bundle, no GPU
# (exit 3), a damaged payload, the stages and the table with a stand-in nvidia-smi.
add_test(NAME GpuCheck.StagesAndTableWithStandIns
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/bench/gpu_check_fake.sh ${CMAKE_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/out/gpu_check_fake)
set_tests_properties(GpuCheck.StagesAndTableWithStandIns PROPERTIES LABELS unit TIMEOUT 120)
# Long: `bench/gpu_check.sh prepare` for real (the GCC nvptx build, the library collection), the
# bundle checked (ldd inside it, size), `run --dry-run` without a GPU and `run --smoke`.
add_test(NAME long.gpu_check_prepare_bundle
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/bench/gpu_check_bundle.sh ${CMAKE_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/out/gpu_check_bundle)
set_tests_properties(long.gpu_check_prepare_bundle PROPERTIES LABELS long TIMEOUT 7200)

# Validation: dry packings of the reference (sec. 4.3.3.6), one ctest each (validate_packing.cpp).
cakeflow_driver(validate_packing validate_packing.cpp)
foreach(mu 0.1 0.3 0.6)
  add_test(NAME validation.packing_dry_mu${mu}
           COMMAND validate_packing run ${mu} ${CMAKE_CURRENT_BINARY_DIR}/out/packing_mu${mu})
  set_tests_properties(validation.packing_dry_mu${mu} PROPERTIES LABELS validation TIMEOUT 400
                       FIXTURES_SETUP packing_dry)
endforeach()
add_test(NAME validation.packing_dry_trend
         COMMAND validate_packing trend ${CMAKE_CURRENT_BINARY_DIR}/out)
set_tests_properties(validation.packing_dry_trend PROPERTIES LABELS validation
                     FIXTURES_REQUIRED packing_dry)

# Validation (issue 4 (g)): sedimentation in glycerin-water against Onoda-Liniger's 0.43, on a
# 9 d x 9 d section of the shipped column (same height and concentration, 1688 spheres); the shipped
# 12 d x 12 d case itself is long.
add_test(NAME validation.packing_liquid_onoda_liniger
         COMMAND validate_packing liquid ${CMAKE_CURRENT_BINARY_DIR}/out/packing_liquid_9d 1688)
set_tests_properties(validation.packing_liquid_onoda_liniger PROPERTIES LABELS validation TIMEOUT 600)
add_test(NAME long.packing_liquid_full_case
         COMMAND validate_packing liquid ${CMAKE_CURRENT_BINARY_DIR}/out/packing_liquid)
set_tests_properties(long.packing_liquid_full_case PROPERTIES LABELS long TIMEOUT 3600)
# The seed-sized cakes (issue 22 point 3): 35,000 spheres (0.716 g), dry and in liquid; the small
# versions are validation.packing_dry_mu0.6 and validation.packing_liquid_onoda_liniger above.
add_test(NAME long.packing_seed_dry
         COMMAND validate_packing seed dry ${CMAKE_CURRENT_BINARY_DIR}/out/packing_seed_dry)
set_tests_properties(long.packing_seed_dry PROPERTIES LABELS long TIMEOUT 36000)
add_test(NAME long.packing_seed_liquid
         COMMAND validate_packing seed liquid ${CMAKE_CURRENT_BINARY_DIR}/out/packing_seed_liquid)
set_tests_properties(long.packing_seed_liquid PROPERTIES LABELS long TIMEOUT 172800)

# Long: the side-by-side pour against LIGGGHTS 3.8 (needs ./setup --peers), not run in CI.
find_program(LIGGGHTS_EXE liggghts)
if(LIGGGHTS_EXE)
  add_test(NAME long.liggghts_pour_side_by_side
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/peer/liggghts_pour.sh $<TARGET_FILE:cakeflow>
                   ${CMAKE_CURRENT_BINARY_DIR}/out/liggghts_pour)
  set_tests_properties(long.liggghts_pour_side_by_side PROPERTIES LABELS long TIMEOUT 1800)
endif()

# Fluid phase (issue 3).
cakeflow_test(test_fluid_operator unit test_fluid_operator.cpp)

# Validation (f): CG iteration counts on 32^3 .. 128^3, Jacobi vs multigrid preconditioning.
cakeflow_driver(validate_cg_scaling validate_cg_scaling.cpp)
add_test(NAME validation.cg_iteration_scaling
         COMMAND validate_cg_scaling ${CMAKE_CURRENT_BINARY_DIR}/out/cg_scaling.md)
set_tests_properties(validation.cg_iteration_scaling PROPERTIES LABELS validation TIMEOUT 300)
cakeflow_test(test_fluid_flows unit test_fluid_flows.cpp)
cakeflow_test(test_fixed_bed unit test_fixed_bed.cpp)
cakeflow_test(test_lubrication unit test_lubrication.cpp)

# Validation (issue 4 (a), (b)): one settling sphere against Turton-Clark; the h/d_p sweep is `long`.
cakeflow_driver(validate_settling validate_settling.cpp)
add_test(NAME validation.settling_zro2_ethanol
         COMMAND validate_settling zro2_ethanol ${CMAKE_CURRENT_BINARY_DIR}/out)
set_tests_properties(validation.settling_zro2_ethanol PROPERTIES LABELS validation TIMEOUT 400)
# Issue 21 (4b): 442.37 um ZrO2 in water on Gidaspow (Wen-Yu; dilute limit = the standard drag
# curve) within 3 % of the reference's measured 15.17 cm/s (15 s on 1 thread).
add_test(NAME validation.settling_zro2_water
         COMMAND validate_settling zro2_water ${CMAKE_CURRENT_BINARY_DIR}/out)
set_tests_properties(validation.settling_zro2_water PROPERTIES LABELS validation TIMEOUT 400)
add_test(NAME long.settling_cell_size_sweep
         COMMAND validate_settling sweep ${CMAKE_CURRENT_BINARY_DIR}/out)
set_tests_properties(long.settling_cell_size_sweep PROPERTIES LABELS long TIMEOUT 3600)
# Issue 21 (4a): every drag law against its own isolated-sphere limit (2 % from Re 1), Re 0.1-1000,
# h/d_p 3, 5, with the self-induced velocity correction (drag.self_induced = true).
cakeflow_driver(validate_settling_laws validate_settling_laws.cpp)
add_test(NAME validation.settling_drag_laws
         COMMAND validate_settling_laws quick ${CMAKE_CURRENT_BINARY_DIR}/out/laws_quick)
set_tests_properties(validation.settling_drag_laws PROPERTIES LABELS validation TIMEOUT 400)
add_test(NAME long.settling_drag_laws_range
         COMMAND validate_settling_laws full ${CMAKE_CURRENT_BINARY_DIR}/out/laws_full)
set_tests_properties(long.settling_drag_laws_range PROPERTIES LABELS long TIMEOUT 3600)

# Issue 23: one multisphere clump settling in water, Lu-Wei-Wei drag (Table 4.10: A within 3 % of
# Eq. 2.28, B broadside within 5 degrees); the full columns with the orientation plots are `long`.
cakeflow_driver(validate_clump_settling validate_clump_settling.cpp)
add_test(NAME validation.clump_settling
         COMMAND validate_clump_settling quick ${CMAKE_CURRENT_BINARY_DIR}/out/clump_quick)
set_tests_properties(validation.clump_settling PROPERTIES LABELS validation TIMEOUT 300)
add_test(NAME long.clump_settling_orientation
         COMMAND validate_clump_settling study ${CMAKE_CURRENT_BINARY_DIR}/out/clump_study)
set_tests_properties(long.clump_settling_orientation PROPERTIES LABELS long TIMEOUT 3600)

# Validation (issue 4 (c), (e)): flow through a DEM-made bed; the h/d_p table is `long`.
cakeflow_driver(validate_fixed_bed validate_fixed_bed.cpp)
add_test(NAME validation.fixed_bed_dem COMMAND validate_fixed_bed dem ${CMAKE_CURRENT_BINARY_DIR}/out)
set_tests_properties(validation.fixed_bed_dem PROPERTIES LABELS validation TIMEOUT 400)
add_test(NAME long.fixed_bed_cell_size_sweep COMMAND validate_fixed_bed sweep ${CMAKE_CURRENT_BINARY_DIR}/out)
set_tests_properties(long.fixed_bed_cell_size_sweep PROPERTIES LABELS long TIMEOUT 7200)
cakeflow_test(test_coupling unit test_coupling.cpp)
cakeflow_test(test_thin_cake unit test_thin_cake.cpp)
cakeflow_test(test_self_induced unit test_self_induced.cpp)

# Validation (issue 4 (d)): restitution in liquid, lubrication + contact, against Eq. 3.7.
cakeflow_driver(validate_restitution validate_restitution.cpp)
add_test(NAME validation.restitution_in_liquid COMMAND validate_restitution ${CMAKE_CURRENT_BINARY_DIR}/out)
set_tests_properties(validation.restitution_in_liquid PROPERTIES LABELS validation TIMEOUT 400)
add_test(NAME long.quiescent_bed_stays_at_rest
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/long/quiescent_bed.sh $<TARGET_FILE:cakeflow>
                 ${CMAKE_CURRENT_BINARY_DIR}/out/quiescent)
set_tests_properties(long.quiescent_bed_stays_at_rest PROPERTIES LABELS long TIMEOUT 1800)

# Validation (issue 4 (f)): hindered settling against Richardson-Zaki.
cakeflow_driver(validate_suspension validate_suspension.cpp)
add_test(NAME validation.suspension_richardson_zaki COMMAND validate_suspension ${CMAKE_CURRENT_BINARY_DIR}/out)
set_tests_properties(validation.suspension_richardson_zaki PROPERTIES LABELS validation TIMEOUT 400)
# Issue 21 (6): the same suspensions with Beetstra against Beetstra's own Model-A prediction (5 %).
add_test(NAME validation.suspension_beetstra_model_a
         COMMAND validate_suspension ${CMAKE_CURRENT_BINARY_DIR}/out/beetstra beetstra)
set_tests_properties(validation.suspension_beetstra_model_a PROPERTIES LABELS validation TIMEOUT 400)

# Validation (issue 5): the closed loop on synthetic data made with an undeclared effect + noise.
cakeflow_driver(validate_calibrate validate_calibrate.cpp)
foreach(scenario lubrication noise extra_variable wall_hindrance ergun_inertial)
  add_test(NAME validation.calibrate_${scenario}
           COMMAND validate_calibrate ${scenario} ${CMAKE_CURRENT_BINARY_DIR}/out $<TARGET_FILE:cakeflow>)
  set_tests_properties(validation.calibrate_${scenario} PROPERTIES LABELS validation TIMEOUT 400)
endforeach()
add_test(NAME long.calibrate_adhesion
         COMMAND validate_calibrate adhesion ${CMAKE_CURRENT_BINARY_DIR}/out $<TARGET_FILE:cakeflow>)
set_tests_properties(long.calibrate_adhesion PROPERTIES LABELS long TIMEOUT 3600)

# Issue 4: restitution_model = "stokes" (Eq. 3.7, sec. 4.3.3.3) and the consolidation kind (sec. 4.3.3.6).
cakeflow_test(test_restitution_model unit test_restitution_model.cpp)
cakeflow_test(test_impact_energy validation test_impact_energy.cpp)
cakeflow_test(test_consolidation unit test_consolidation.cpp)
cakeflow_driver(validate_consolidation validate_consolidation.cpp)
add_test(NAME validation.consolidation_live_bed COMMAND validate_consolidation ${CMAKE_CURRENT_BINARY_DIR}/out)
set_tests_properties(validation.consolidation_live_bed PROPERTIES LABELS validation TIMEOUT 400)

# The layout rules of docs/architecture.md, checked on the source tree (tests/test_structure.py).
find_program(CAKEFLOW_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT CAKEFLOW_PYTHON3)
  find_program(CAKEFLOW_PYTHON3 python3 REQUIRED)
endif()
foreach(check include_is_kernel_api_only laws_are_included_from_the_api coupling_schedule_in_one_place
              case_enums_named_only_in_case_cpp no_long_functions)
  add_test(NAME Structure.${check}
           COMMAND ${CAKEFLOW_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_structure.py ${CMAKE_SOURCE_DIR} ${check})
  set_tests_properties(Structure.${check} PROPERTIES LABELS unit)
endforeach()

# Issue 22, 4 (f): the consolidation Re sweep of cases/studies/consolidation/ (its driver states the
# bounds and their reasons). The small version: mu_s 0.6, 800 spheres, Re 5 and 58, and the
# spin-damping guard at the reference's time.dt (one thread: as fast as two on a shared 2-core
# machine, 50 s); the full sweep (three mu_s x 8 Re, about 10 min on one thread) is long.
add_test(NAME validation.consolidation_study_small
         COMMAND ${CAKEFLOW_PYTHON3} ${CMAKE_SOURCE_DIR}/cases/studies/consolidation/study.py
                 $<TARGET_FILE:cakeflow> ${CMAKE_CURRENT_BINARY_DIR}/out/consolidation_study_small
                 --quick --check --threads 1)
set_tests_properties(validation.consolidation_study_small PROPERTIES LABELS validation TIMEOUT 400)
add_test(NAME long.consolidation_study_re_sweep
         COMMAND ${CAKEFLOW_PYTHON3} ${CMAKE_SOURCE_DIR}/cases/studies/consolidation/study.py
                 $<TARGET_FILE:cakeflow> ${CMAKE_CURRENT_BINARY_DIR}/out/consolidation_study
                 --check --jobs 2 --threads 1
                 --png ${CMAKE_CURRENT_BINARY_DIR}/out/consolidation_study/consolidation_study.png)
set_tests_properties(long.consolidation_study_re_sweep PROPERTIES LABELS long TIMEOUT 14400)

# Issue 22, 4 (a): the dry packing study of cases/studies/packing_dry/ (its driver states the
# bounds and their reasons): mu_s 0.6 / 0.3 / 0.1 through `cakeflow sweep`. The small version (500
# spheres on 7 d x 7 d, three pours, two at a time) is validation; the seed-sized bed (35,000
# spheres, 0.716 g; hours on one thread) is long.
add_test(NAME validation.packing_dry_study_small
         COMMAND ${CAKEFLOW_PYTHON3} ${CMAKE_SOURCE_DIR}/cases/studies/packing_dry/study.py
                 $<TARGET_FILE:cakeflow> ${CMAKE_CURRENT_BINARY_DIR}/out/packing_dry_study_small
                 --quick --check --jobs 2 --threads 1)
set_tests_properties(validation.packing_dry_study_small PROPERTIES LABELS validation TIMEOUT 300)
add_test(NAME long.packing_dry_study
         COMMAND ${CAKEFLOW_PYTHON3} ${CMAKE_SOURCE_DIR}/cases/studies/packing_dry/study.py
                 $<TARGET_FILE:cakeflow> ${CMAKE_CURRENT_BINARY_DIR}/out/packing_dry_study
                 --check --jobs 2 --threads 1
                 --png ${CMAKE_CURRENT_BINARY_DIR}/out/packing_dry_study/packing_dry_study.png)
set_tests_properties(long.packing_dry_study PROPERTIES LABELS long TIMEOUT 36000)
# Issue 22, 4 (c): friction in liquid (Table 4.6, Fig. 4.4, Eq. 4.3), cases/studies/friction_liquid/
# (its driver states the bounds and their reasons). The small version: mu_s 0.03 and 0.6 at mu_r
# 0.002 on a 375-sphere bed, the two runs at once (one thread each); the full grid (5 mu_s x 3 mu_r
# on 750 spheres, Eq. 4.3 fitted to it) is long.
add_test(NAME validation.friction_liquid_study_small
         COMMAND ${CAKEFLOW_PYTHON3} ${CMAKE_SOURCE_DIR}/cases/studies/friction_liquid/study.py
                 $<TARGET_FILE:cakeflow> ${CMAKE_CURRENT_BINARY_DIR}/out/friction_liquid_study_small
                 --quick --check --jobs 2 --threads 1)
set_tests_properties(validation.friction_liquid_study_small PROPERTIES LABELS validation TIMEOUT 900)
add_test(NAME long.friction_liquid_study_grid
         COMMAND ${CAKEFLOW_PYTHON3} ${CMAKE_SOURCE_DIR}/cases/studies/friction_liquid/study.py
                 $<TARGET_FILE:cakeflow> ${CMAKE_CURRENT_BINARY_DIR}/out/friction_liquid_study
                 --check --jobs 2 --threads 1
                 --png ${CMAKE_CURRENT_BINARY_DIR}/out/friction_liquid_study/friction_liquid.png)
set_tests_properties(long.friction_liquid_study_grid PROPERTIES LABELS long TIMEOUT 14400)

# Issue 22, 4 (g): the bi-disperse 4:1 cake study of cases/studies/bidisperse_4to1/ (Table 4.7,
# Fig. 4.11; its driver states the bounds and their reasons; a dry stand-in, docs/validation.md).
# The small version: the 40 um end (250 spheres) with and without adhesion and the 0.5 : 0.5
# mixture without adhesion in a 2.5 d_b column (1.9e8 particle-steps: 39 s on the loaded shared
# machine, about 20 s on a quiet core); the full study (mixtures 0.5 / 0.35 / 0.25 and both ends,
# with and without adhesion, mu_s 0.6; 27 min on one thread) is long.
add_test(NAME validation.bidisperse_4to1_small
         COMMAND ${CAKEFLOW_PYTHON3} ${CMAKE_SOURCE_DIR}/cases/studies/bidisperse_4to1/study.py
                 $<TARGET_FILE:cakeflow> ${CMAKE_CURRENT_BINARY_DIR}/out/bidisperse_4to1_small
                 --quick --check --threads 1)
set_tests_properties(validation.bidisperse_4to1_small PROPERTIES LABELS validation TIMEOUT 400)
add_test(NAME long.bidisperse_4to1_study
         COMMAND ${CAKEFLOW_PYTHON3} ${CMAKE_SOURCE_DIR}/cases/studies/bidisperse_4to1/study.py
                 $<TARGET_FILE:cakeflow> ${CMAKE_CURRENT_BINARY_DIR}/out/bidisperse_4to1
                 --check --jobs 2 --threads 1
                 --png ${CMAKE_CURRENT_BINARY_DIR}/out/bidisperse_4to1/bidisperse_4to1.png)
set_tests_properties(long.bidisperse_4to1_study PROPERTIES LABELS long TIMEOUT 14400)

# Issue 22, 4 (g): the bi-disperse 2:1 consolidation of cases/studies/bidisperse_2to1/ (Table 4.8,
# Eqs. 4.10-4.12; three mixtures x 6 Re through `cakeflow sweep`; its driver states the bounds).
add_test(NAME long.bidisperse_2to1_consolidation
         COMMAND ${CAKEFLOW_PYTHON3} ${CMAKE_SOURCE_DIR}/cases/studies/bidisperse_2to1/study.py
                 $<TARGET_FILE:cakeflow> ${CMAKE_CURRENT_BINARY_DIR}/out/bidisperse_2to1
                 --check --jobs 2 --threads 1
                 --png ${CMAKE_CURRENT_BINARY_DIR}/out/bidisperse_2to1/bidisperse_2to1.png)
set_tests_properties(long.bidisperse_2to1_consolidation PROPERTIES LABELS long TIMEOUT 28800)

# The hand-computed drag values of test_coupling.cpp (DragLaws.MatchHandComputedValues) against the
# independent Python transcription that produced them (tests/drag_values.py; 1e-12 relative).
add_test(NAME DragLaws.HandValuesScript
         COMMAND ${CAKEFLOW_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/drag_values.py --check
                 ${CMAKE_CURRENT_SOURCE_DIR}/test_coupling.cpp)
set_tests_properties(DragLaws.HandValuesScript PROPERTIES LABELS unit)

# Issue 23: the multisphere bodies in result.h5 (orientation, shape descriptors) and result.xdmf,
# read with h5py (tests/test_body_output.py; a 20 ms run, about a second).
add_test(NAME Output.BodiesReadWithH5py
         COMMAND ${CAKEFLOW_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_body_output.py
                 $<TARGET_FILE:cakeflow> ${CMAKE_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/out/body_output)
set_tests_properties(Output.BodiesReadWithH5py PROPERTIES LABELS unit SKIP_RETURN_CODE 77)

# The result files through their real consumers: h5py and ParaView's Xdmf3ReaderS, Xdmf3ReaderT and
# legacy XDMFReader at every time step (tests/test_output_readers.py). Skipped (exit 77) where
# Debian's paraview is not installed (./setup --viewers).
find_program(CAKEFLOW_PVPYTHON pvpython PATHS /usr/bin)
if(NOT CAKEFLOW_PVPYTHON)
  set(CAKEFLOW_PVPYTHON /usr/bin/pvpython)
endif()
add_test(NAME validation.paraview_readers
         COMMAND ${CAKEFLOW_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_output_readers.py
                 $<TARGET_FILE:cakeflow> ${CMAKE_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/out/paraview_readers
                 ${CAKEFLOW_PVPYTHON})
set_tests_properties(validation.paraview_readers PROPERTIES LABELS validation TIMEOUT 300
                     SKIP_RETURN_CODE 77)
# Validation: a pour killed with SIGKILL at 24 seeded random moments, each then resumed (about a
# minute on one core; validate_killed_runs.cpp).
cakeflow_test(validate_killed_runs validation validate_killed_runs.cpp)

# Issue 23: Table 4.14's dry void fractions of clumps C, D, E (cases/studies/clump_packing/; the
# driver states the bounds and their reasons). The small version: C and E, 600 particles each in a
# 6 d_pv x 6 d_pv column, one thread (about 20 s); the seed-sized beds (43,980 each) are long.
add_test(NAME validation.clump_packing_small
         COMMAND ${CAKEFLOW_PYTHON3} ${CMAKE_SOURCE_DIR}/cases/studies/clump_packing/study.py
                 $<TARGET_FILE:cakeflow> ${CMAKE_CURRENT_BINARY_DIR}/out/clump_packing_small
                 --quick --check --threads 1)
set_tests_properties(validation.clump_packing_small PROPERTIES LABELS validation TIMEOUT 300)
add_test(NAME long.clump_packing_table_4_14
         COMMAND ${CAKEFLOW_PYTHON3} ${CMAKE_SOURCE_DIR}/cases/studies/clump_packing/study.py
                 $<TARGET_FILE:cakeflow> ${CMAKE_CURRENT_BINARY_DIR}/out/clump_packing
                 --check --jobs 2 --threads 1)
set_tests_properties(long.clump_packing_table_4_14 PROPERTIES LABELS long TIMEOUT 172800)
