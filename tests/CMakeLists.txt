find_package(GTest REQUIRED)
include(GoogleTest)

# MPFI / MPFR / GMP: the independent high-precision oracles (tests only).
find_path(MPFI_INCLUDE_DIR mpfi.h REQUIRED)
find_library(MPFI_LIBRARY mpfi REQUIRED)
find_library(MPFR_LIBRARY mpfr REQUIRED)
find_library(GMP_LIBRARY gmp REQUIRED)
add_library(cedar_mpfi INTERFACE)
target_include_directories(cedar_mpfi INTERFACE ${MPFI_INCLUDE_DIR})
target_link_libraries(cedar_mpfi INTERFACE ${MPFI_LIBRARY} ${MPFR_LIBRARY} ${GMP_LIBRARY})

# Independent oracles: they read scene JSON themselves and never call cedar's shape code.
file(GLOB CEDAR_ORACLE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/oracles/*.cpp)
list(FILTER CEDAR_ORACLE_SOURCES EXCLUDE REGEX "_selftest\\.cpp$")  # the oracles' own tests
if(CEDAR_ORACLE_SOURCES)
  add_library(cedar_oracles STATIC ${CEDAR_ORACLE_SOURCES})
  target_include_directories(cedar_oracles PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(cedar_oracles PUBLIC cedar_mpfi nlohmann_json::nlohmann_json PRIVATE cedar_warnings)
else()
  add_library(cedar_oracles INTERFACE)
  target_include_directories(cedar_oracles INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
endif()

# cedar_test(<name> SOURCES <files...> [LABELS <labels...>] [LONG])
#   Builds one GoogleTest executable; each TEST becomes a ctest entry (label "unit").
#   LONG also registers the whole executable once more with CEDAR_TEST_FULL=1 and label "long"
#   (run with: ctest --test-dir build/release -L long).
function(cedar_test name)
  cmake_parse_arguments(T "LONG" "" "SOURCES;LABELS;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE cedar cedar_oracles cedar_mpfi cedar_warnings cedar_fp
                        GTest::gtest GTest::gmock GTest::gtest_main ${T_LIBS})
  target_compile_definitions(${name} PRIVATE CEDAR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
  if(T_LABELS)
    # gtest_discover_tests passes a list-valued property on as separate words (LABELS unit x
    # makes x a property name), so the extra labels are set by a script ctest includes after the
    # discovered tests: it sees their names in ${name}_TESTS.
    set(labels_script ${CMAKE_CURRENT_BINARY_DIR}/${name}_labels.cmake)
    file(WRITE ${labels_script}
         "foreach(t IN LISTS ${name}_TESTS)\n"
         "  set_tests_properties(\"\${t}\" PROPERTIES LABELS \"unit;${T_LABELS}\")\n"
         "endforeach()\n")
    set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${labels_script})
  endif()
  if(T_LONG)
    add_test(NAME ${name}.full COMMAND ${name})
    set_tests_properties(${name}.full PROPERTIES LABELS long ENVIRONMENT CEDAR_TEST_FULL=1)
  endif()
endfunction()

# cedar_release_only(<executable> <test names...>)
#   Labels single tests of <executable> "unit;release_only": the asan preset excludes the label, so
#   they run in the release build only (docs/testing.md "Release-only tests" says which and why).
#   A listed name the built executable does not have is reported when ctest reads the tests, so a
#   renamed test cannot silently return to the ASan run.
function(cedar_release_only name)
  set(script ${CMAKE_CURRENT_BINARY_DIR}/${name}_release_only.cmake)
  set(body "")
  foreach(t IN LISTS ARGN)
    # list(FIND), not IN_LIST: ctest reads this file without the project's policies (CMP0057).
    string(APPEND body "list(FIND ${name}_TESTS \"${t}\" found)\n"
                       "if(NOT found EQUAL -1)\n"
                       "  set_tests_properties(\"${t}\" PROPERTIES LABELS \"unit;release_only\")\n"
                       "elseif(${name}_TESTS)\n"
                       "  message(WARNING \"cedar_release_only: ${name} has no test ${t}\")\n"
                       "endif()\n")
  endforeach()
  file(WRITE ${script} "${body}")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${script})
endfunction()

# ---- the tests (one executable per source file they mirror) ----
cedar_test(interval_test SOURCES interval_test.cpp LONG)
cedar_test(tape_test SOURCES tape_test.cpp LONG)
cedar_test(shape_test SOURCES shape_test.cpp LONG)
cedar_test(scene_test SOURCES scene_test.cpp)
# docs/scene.md "expect": every example's stated components, cavities and genus against its mesh.
cedar_test(examples_topology_test SOURCES examples/examples_topology_test.cpp)
cedar_test(cli_test SOURCES cli_test.cpp)
target_compile_definitions(cli_test PRIVATE CEDAR_CLI_PATH="$<TARGET_FILE:cedar_cli>")
add_dependencies(cli_test cedar_cli)
# Issue 11: the eight bugs found by breaking the CLI, and the output rules (docs/cli.md).
cedar_test(hardening_test SOURCES cli/hardening_test.cpp LONG)
target_compile_definitions(hardening_test PRIVATE CEDAR_CLI_PATH="$<TARGET_FILE:cedar_cli>"
                                                $<$<BOOL:${CEDAR_HAVE_OPENVDB}>:CEDAR_TEST_VDB=1>)
add_dependencies(hardening_test cedar_cli)
cedar_test(stream_test SOURCES cli/stream_test.cpp LONG)
target_compile_definitions(stream_test PRIVATE CEDAR_CLI_PATH="$<TARGET_FILE:cedar_cli>")
add_dependencies(stream_test cedar_cli)
target_link_libraries(stream_test PRIVATE nlohmann_json::nlohmann_json)
# Every JSON key the CLI prints is named in docs/cli.md (every command with --json, each form).
# These three check documents, not memory: release build only (release_only keeps them out of ASan).
add_test(NAME Cli.JsonKeysAreNamedInCliMd
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/cli/json_keys_test.py
                 $<TARGET_FILE:cedar_cli> ${PROJECT_SOURCE_DIR})
set_tests_properties(Cli.JsonKeysAreNamedInCliMd PROPERTIES LABELS "unit;release_only")
# Every option of every command's --help is in its docs/cli.md section, and every option a
# section's synopsis shows is in --help.
add_test(NAME Cli.HelpOptionsMatchCliMd
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/cli/help_options_test.py
                 $<TARGET_FILE:cedar_cli> ${PROJECT_SOURCE_DIR})
set_tests_properties(Cli.HelpOptionsMatchCliMd PROPERTIES LABELS "unit;release_only")
# README.md and docs/*.md: the paths, pictures and sections they name exist.
add_test(NAME Docs.LinksResolve
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/docs/links_test.py ${PROJECT_SOURCE_DIR})
set_tests_properties(Docs.LinksResolve PROPERTIES LABELS "unit;release_only")
cedar_test(oracle_selftest SOURCES oracles/oracle_selftest.cpp)
cedar_test(frame_test SOURCES frame_test.cpp)
cedar_test(grid_test SOURCES grid_test.cpp)
target_include_directories(grid_test PRIVATE ${PROJECT_SOURCE_DIR}/src)  # core/window.hpp
cedar_test(to_cdr_test SOURCES convert/to_cdr_test.cpp LONG)
cedar_test(to_tir_test SOURCES convert/to_tir_test.cpp LONG)
cedar_test(to_bir_test SOURCES convert/to_bir_test.cpp LONG)
cedar_test(rasterize_test SOURCES convert/rasterize_test.cpp LONG)
cedar_test(cdr_to_tir_test SOURCES convert/cdr_to_tir_test.cpp LONG)
cedar_test(tir_to_bir_test SOURCES convert/tir_to_bir_test.cpp LONG)
cedar_test(resample_test SOURCES convert/resample_test.cpp LONG)
cedar_test(properties_test SOURCES properties/properties_test.cpp)
# SPEC §3.2 claims_at (union of balls) against brute force and exact balls; dense arrays (issue 10).
cedar_test(claims_test SOURCES properties/claims_test.cpp LONG)
cedar_test(dense_test SOURCES dense_test.cpp)
cedar_test(native_test SOURCES io/native_test.cpp LONG)
cedar_test(native_v2_test SOURCES io/native_v2_test.cpp LONG LIBS cedar_native_deps)
# Version-2 chunks encoded apart and assembled elsewhere (src/io/native_chunks.hpp, cedar-mpi).
cedar_test(native_chunks_test SOURCES io/native_chunks_test.cpp)
target_include_directories(native_chunks_test PRIVATE ${PROJECT_SOURCE_DIR}/src)
# SPEC §9 interchange: NRRD, MetaImage, OpenVDB level sets; real clients (VTK, pyopenvdb) read
# the exports (skipped, exit 77, only when the python module is absent).
cedar_test(nrrd_test SOURCES io/nrrd_test.cpp LIBS cedar_native_deps)
cedar_test(metaimage_test SOURCES io/metaimage_test.cpp LIBS cedar_native_deps)
# Issue 19 item 5: the streamed export (src/io/volume.hpp) against a cell-by-cell oracle.
find_package(ZLIB REQUIRED)
cedar_test(volume_test SOURCES io/volume_test.cpp LIBS cedar_native_deps ZLIB::ZLIB)
target_include_directories(volume_test PRIVATE ${PROJECT_SOURCE_DIR}/src)
if(CEDAR_HAVE_OPENVDB)
  cedar_test(vdb_test SOURCES io/vdb_test.cpp LIBS cedar_openvdb)
  # The OpenVDB plugin's loader (src/io/plugin_loader.hpp): search order, missing / broken plugin.
  cedar_test(plugin_loader_test SOURCES io/plugin_loader_test.cpp)
  target_include_directories(plugin_loader_test PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_compile_definitions(plugin_loader_test PRIVATE CEDAR_CLI_PATH="$<TARGET_FILE:cedar_cli>"
    CEDAR_TEST_PLUGIN_RELATIVE_DIR="${CEDAR_PLUGIN_RELATIVE_DIR}"
    CEDAR_TEST_PLUGIN_BUILD_DIR="${CEDAR_PLUGIN_BUILD_DIR}"
    CEDAR_TEST_SOME_SHARED_OBJECT="$<TARGET_FILE:ZLIB::ZLIB>")
  add_dependencies(plugin_loader_test cedar_cli)
endif()
foreach(client vtk_reads_exports openvdb_reads_exports)
  add_test(NAME clients.${client}
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/clients/${client}.py
                   $<TARGET_FILE:cedar_cli> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/clients)
  set_tests_properties(clients.${client} PROPERTIES LABELS "unit;clients" SKIP_RETURN_CODE 77)
endforeach()
# Issue 18: the same clients against sabotaged exports (CEDAR_CLIENT_SABOTAGE=1, see each script)
# must report failures: this shows that their comparisons bite.
foreach(client vtk_reads_exports openvdb_reads_exports)
  add_test(NAME clients_sabotaged.${client}
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/clients/${client}.py
                   $<TARGET_FILE:cedar_cli> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/clients_sabotaged)
  set_tests_properties(clients_sabotaged.${client} PROPERTIES LABELS "unit;clients;sabotage"
                       ENVIRONMENT CEDAR_CLIENT_SABOTAGE=1 SKIP_RETURN_CODE 77
                       PASS_REGULAR_EXPRESSION "[1-9][0-9]* failures")
endforeach()
cedar_test(mesh_io_test SOURCES io/mesh_io_test.cpp LONG)
# SPEC §6.1–§6.3: the cell-set distance kernel (an internal header of src/) and BIR / TIR → CDR.
cedar_test(cell_set_distance_test SOURCES convert/cell_set_distance_test.cpp LONG)
target_include_directories(cell_set_distance_test PRIVATE ${PROJECT_SOURCE_DIR}/src)
cedar_test(bir_to_cdr_test SOURCES convert/bir_to_cdr_test.cpp LONG)
cedar_test(tir_to_cdr_test SOURCES convert/tir_to_cdr_test.cpp LONG)
# SPEC §8 "Pictures", §9: PNG I/O and cedar render; RenderFigures.* runs examples/figures.sh into a
# temporary directory and decodes every PNG it writes.
cedar_test(render_test SOURCES render/render_test.cpp)
target_compile_definitions(render_test PRIVATE CEDAR_CLI_PATH="$<TARGET_FILE:cedar_cli>")
add_dependencies(render_test cedar_cli)
# SPEC §7: CDR → BMR by marching simplices (src/mesh/cdr_to_mesh.cpp).
cedar_test(cdr_to_mesh_test SOURCES mesh/cdr_to_mesh_test.cpp LONG)
# issue 14; release_only: serial and ~85 s of CPU in release, several times that under ASan
cedar_test(adaptive_mesh_test SOURCES mesh/adaptive_mesh_test.cpp LABELS release_only LONG)
# Issue 14 (speed): the coarse start's estimate image against the exact ball.
cedar_test(coarse_start_test SOURCES mesh/coarse_start_test.cpp)
target_include_directories(coarse_start_test PRIVATE ${PROJECT_SOURCE_DIR}/src)  # mesh/coarse_start.hpp
# SPEC §7, appendix A, Alg 10: Kuhn decomposition, mesh checks, BIR / TIR → BMR.
cedar_test(kuhn_test SOURCES mesh/kuhn_test.cpp)
cedar_test(check_mesh_test SOURCES mesh/check_mesh_test.cpp)
target_include_directories(check_mesh_test PRIVATE ${PROJECT_SOURCE_DIR}/src)  # mesh/vertex_link.hpp
cedar_test(bir_to_mesh_test SOURCES mesh/bir_to_mesh_test.cpp LONG)
# Operations on images (issue 15).
cedar_test(offset_test SOURCES operations/offset_test.cpp LONG)
cedar_test(csg_test SOURCES operations/csg_test.cpp)
cedar_test(shell_test SOURCES operations/shell_test.cpp LONG)

# ---- the long sample (issue 18, docs/testing.md "Long tests") ----
# The `long` label runs whole executables with CEDAR_TEST_FULL=1 and costs far more than CI's
# budget (BirToMesh.Blocks4D alone, the 65 535 4-D blocks, took 8 min here); .ci/run runs this
# sample of it instead, in the release build only: the full case counts of the CSG and
# one-step-mutation oracles, the 4-D ball at σ = ½ with its convergence, the reader mutations.
function(cedar_long_sample exe filter)
  string(REGEX REPLACE "[*:]" "_" what "${filter}")
  add_test(NAME long_sample.${what} COMMAND ${exe} --gtest_filter=${filter})
  set_tests_properties(long_sample.${what} PROPERTIES LABELS "long;long_sample"
                       ENVIRONMENT CEDAR_TEST_FULL=1)
endfunction()
cedar_long_sample(cdr_to_mesh_test CdrToMesh.FourDimensionalBallIsAClosedThreeManifold)
cedar_long_sample(to_cdr_test ToCdr.CsgScenesAreValid2D:ToCdr.CsgScenesAreValid1D:ToCdr.CsgScenesAreValid4D)
cedar_long_sample(properties_test Properties.*OneStepMutations*)
cedar_long_sample(mesh_io_test MeshMalformed.RandomMutationsNeverCrash)

# The mutant library and its tests are not built under the sanitizers: the asan preset excludes
# the sabotage label, and building another copy of the library there only costs CI time.
if(NOT CEDAR_SANITIZE)

# ---- sabotage (issue 18, docs/testing.md): ONE mutant library, the mutation chosen at run time ----
# cedar_mutant is the library compiled with CEDAR_SABOTAGE_HOOKS (src/core/sabotage.hpp); the
# environment variable CEDAR_SABOTAGE names the active mutation. Each entry below runs one test
# (or filter) against one mutation and passes only if GoogleTest reports a failed test — an abort
# (e.g. a misspelt mutation) does not count. sabotage.none.* runs the mutant with no mutation and
# must pass, so the hooks are inert when unset. The real libcedar never sees the define.
add_library(cedar_mutant STATIC ${CEDAR_LIBRARY_SOURCES})
# PUBLIC: the rounding mutations sit in an inline public header (RoundingScope in
# cedar/interval.hpp), so every test executable linking the mutant compiles them too (one
# definition on both sides); their declarations are force-included, which keeps interval.hpp the
# same line for line in the real build (src/core/sabotage_interval.hpp). Test-only targets.
target_compile_definitions(cedar_mutant PUBLIC CEDAR_SABOTAGE_HOOKS)
target_compile_options(cedar_mutant PUBLIC -include ${PROJECT_SOURCE_DIR}/src/core/sabotage_interval.hpp)
target_include_directories(cedar_mutant PUBLIC ${PROJECT_SOURCE_DIR}/include ${PROJECT_BINARY_DIR}/generated
                           PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(cedar_mutant PUBLIC nlohmann_json::nlohmann_json TBB::tbb
                      PRIVATE cedar_native_deps cedar_warnings cedar_fp)
set(CEDAR_MUTANT_TESTS)
function(cedar_mutant_test name source)
  add_executable(${name}_mutant ${source})
  target_include_directories(${name}_mutant PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name}_mutant PRIVATE CEDAR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(${name}_mutant PRIVATE cedar_mutant cedar_oracles cedar_mpfi cedar_warnings
                        cedar_fp GTest::gtest GTest::gmock GTest::gtest_main)
endfunction()
# cedar_mutation(<test> <mutation> <gtest filter> [EXPECT <regex>] [ENV <var=value>...]): the
# test must fail under the mutation; the ctest entry is sabotage.<mutation>.<filter>. EXPECT
# replaces the default (GoogleTest's list of failed tests) by the oracle's own message.
function(cedar_mutation test mutation filter)
  cmake_parse_arguments(M "" "EXPECT" "ENV" ${ARGN})
  if(NOT M_EXPECT)
    set(M_EXPECT "\\[  FAILED  \\] [0-9]+ tests?, listed below")
  endif()
  string(REGEX REPLACE "[*:]" "_" what "${filter}")
  set(entry sabotage.${mutation}.${what})
  add_test(NAME ${entry} COMMAND ${test}_mutant --gtest_filter=${filter})
  set_tests_properties(${entry} PROPERTIES LABELS "unit;sabotage"
                       ENVIRONMENT "CEDAR_SABOTAGE=${mutation};${M_ENV}"
                       PASS_REGULAR_EXPRESSION "${M_EXPECT}")
endfunction()
cedar_mutant_test(to_cdr_test convert/to_cdr_test.cpp)
cedar_mutant_test(properties_test properties/properties_test.cpp)
cedar_mutant_test(cdr_to_mesh_test mesh/cdr_to_mesh_test.cpp)
cedar_mutant_test(bir_to_mesh_test mesh/bir_to_mesh_test.cpp)
cedar_mutant_test(bir_to_cdr_test convert/bir_to_cdr_test.cpp)
cedar_mutant_test(interval_test interval_test.cpp)
cedar_mutant_test(shape_test shape_test.cpp)
cedar_mutant_test(tir_to_cdr_test convert/tir_to_cdr_test.cpp)
# The good build: no mutation, every test passes.
add_test(NAME sabotage.none.properties_test COMMAND properties_test_mutant)
add_test(NAME sabotage.none.to_cdr_test COMMAND to_cdr_test_mutant
         --gtest_filter=ToCdr.ExactPrimitivesAreValidAndTight2D:ToCdr.CsgScenesAreValid2D:ToCdr.DyadicBoundariesOnTheGrid2D)
add_test(NAME sabotage.none.interval_test COMMAND interval_test_mutant)
# shape_test: the entries rely on *Exact* (12 tests, about 30 s of CPU) and both one-sided tests;
# the good build runs one exact primitive per dimension (the hooks are the same for every kind:
# RoundingScope and Tape::eval(box); the ball's tape hook is the ball's) and both one-sided tests.
add_test(NAME sabotage.none.shape_test COMMAND shape_test_mutant
         --gtest_filter=Shape/ExactPrimitive2D.*/ball:Shape/ExactPrimitive3D.*/ball:Shape.OneSidedBoundsOfCsgAndOffsets2D:Shape.OneSidedBoundsOfCsgAndOffsets3D)
set_tests_properties(sabotage.none.interval_test PROPERTIES ENVIRONMENT CEDAR_INTERVAL_TEST_CASES=3000)
set_tests_properties(sabotage.none.properties_test sabotage.none.to_cdr_test
                     sabotage.none.interval_test sabotage.none.shape_test PROPERTIES
                     LABELS "unit;sabotage")
# The mutations and the oracles that catch them (docs/testing.md lists the same).
cedar_mutation(to_cdr_test quantiser_up "ToCdr.ExactPrimitivesAreValidAndTight3D")
cedar_mutation(to_cdr_test quantiser_down "ToCdr.ExactPrimitivesAreValidAndTight3D")
cedar_mutation(bir_to_cdr_test quantiser_up "BirToCdr.CorrectAndTightForItsShape3D")
cedar_mutation(to_cdr_test sign_per_tile "ToCdr.ExactPrimitivesAreValidAndTight2D")
cedar_mutation(to_cdr_test csg_overclaim "ToCdr.CsgScenesAreValid3D")
cedar_mutation(properties_test quantiser_up "Properties.ConversionOutputsAreConsistentCorrectAndTight")
cedar_mutation(properties_test quantiser_down "Properties.ConversionOutputsAreConsistentCorrectAndTight")
cedar_mutation(properties_test sign_per_tile "Properties.ConversionOutputsAreConsistentCorrectAndTight")
cedar_mutation(properties_test csg_overclaim "Properties.ConversionOutputsAreConsistentCorrectAndTight")
cedar_mutation(cdr_to_mesh_test dropped_triangle "CdrToMesh.KnownTopologies")
cedar_mutation(cdr_to_mesh_test flipped_face "CdrToMesh.KnownTopologies")
cedar_mutation(bir_to_mesh_test dropped_triangle "BirToMesh.TestBall")
cedar_mutation(bir_to_mesh_test flipped_face "BirToMesh.TestBall")
# A wrong tape: check_correct / check_tight walk the node tree (src/verify), so they see it.
cedar_mutation(properties_test tape_ball "Properties.ConversionOutputsAreConsistentCorrectAndTight")
# Boundaries on the grid and 1-D / 4-D images see the quantiser's over-claim too.
cedar_mutation(to_cdr_test quantiser_up "ToCdr.DyadicBoundariesOnTheGrid2D")
cedar_mutation(to_cdr_test quantiser_up "ToCdr.ExactPrimitivesAreValidAndTight1D")
# Outward rounding (the inline kernels of the public headers and the safe operations): the
# MPFI containment tests must print their own violation message, the shape test its own.
foreach(t IntervalContainment.Add IntervalContainment.Sub IntervalContainment.Mul
          IntervalContainment.Div IntervalContainment.Sqr IntervalContainment.Sqrt
          IntervalContainment.Distance IntervalContainment.Width IntervalContainment.UpwardAdd
          IntervalContainment.UpwardSub IntervalContainment.UpwardMul IntervalContainment.UpwardDiv
          IntervalContainment.UpwardSqr IntervalContainment.UpwardSqrt
          IntervalContainment.UpwardDistance IntervalContainment.UpwardNorm
          IntervalRoundingModes.Downward IntervalRoundingModes.Upward
          IntervalRoundingModes.TowardZero IntervalRoundingModes.FlushToZeroDenormalsAreZero)
  foreach(mutation rounding_nearest rounding_down)
    cedar_mutation(interval_test ${mutation} ${t} EXPECT "containment violated"
                   ENV CEDAR_INTERVAL_TEST_CASES=3000)
  endforeach()
endforeach()
cedar_mutation(shape_test rounding_nearest "*Exact*" EXPECT "not in the interval")
cedar_mutation(shape_test rounding_down "*Exact*" EXPECT "not in the interval")
# The batched interval kernel of the conversions (IntervalKernel, run_lanes) likewise.
cedar_mutant_test(tape_test tape_test.cpp)
foreach(mutation rounding_nearest rounding_down)
  cedar_mutation(tape_test ${mutation} "*KernelBatchesEncloseTheExactDistance*"
                 EXPECT "not in the interval")
endforeach()
add_test(NAME sabotage.none.tape_test COMMAND tape_test_mutant
         --gtest_filter=*KernelBatchesEncloseTheExactDistance*)
set_tests_properties(sabotage.none.tape_test PROPERTIES LABELS "unit;sabotage")
# Item 5: the one-sided bounds of union / intersection / difference / offset (weak_only keeps
# the weak contract, so Shape.WeakOperatorsKeepTheContract* cannot see it); the CDR mesh's
# vertices at the interpolant's zero; the extreme shapes a TIR represents.
cedar_mutation(shape_test weak_only "Shape.OneSidedBoundsOfCsgAndOffsets2D")
cedar_mutation(shape_test weak_only "Shape.OneSidedBoundsOfCsgAndOffsets3D")
cedar_mutation(cdr_to_mesh_test moved_vertex "CdrToMesh.KnownTopologies")
cedar_mutation(tir_to_cdr_test quantiser_up "TirToCdr.CorrectForTheExtremeShapesTheTirRepresents2D")
cedar_mutation(to_cdr_test csg_overclaim "ToCdr.CsgWithTolerancesIsValidForEveryMember2D")
# Item 10: boundaries on the grid in the other conversions.
cedar_mutation(tir_to_cdr_test quantiser_up "TirToCdr.DyadicBoundariesOnTheGrid2D")
# Item 10 (oracles3): mutations that only boundaries on the grid expose — an over-claim at exact
# ties of the quantiser, a zero distance counted as outside (to_bir, to_tir), the closed ball
# instead of the open one (cdr_to_tir) — each caught by the dyadic test of its conversion.
cedar_mutant_test(to_bir_test convert/to_bir_test.cpp)
cedar_mutant_test(to_tir_test convert/to_tir_test.cpp)
cedar_mutant_test(cdr_to_tir_test convert/cdr_to_tir_test.cpp)
cedar_mutant_test(resample_test convert/resample_test.cpp)
cedar_mutation(to_bir_test zero_outside "ToBir.DyadicBoundariesOnTheGrid2D")
cedar_mutation(to_tir_test zero_outside "ToTir.DyadicBoundariesOnTheGrid2D")
cedar_mutation(cdr_to_tir_test quantiser_tie "CdrToTir.DyadicBoundariesOnTheGrid2D")
cedar_mutation(to_cdr_test quantiser_tie "ToCdr.DyadicBoundariesOnTheGrid2D")
cedar_mutation(bir_to_cdr_test quantiser_tie "BirToCdr.DyadicBoundariesOnTheGrid2D")
cedar_mutation(tir_to_cdr_test quantiser_tie "TirToCdr.ExtremeShapesExactly2D")
cedar_mutation(resample_test quantiser_tie "Resample.DyadicBoundariesOnTheGrid2D")
# Item 5 (oracles3): the extreme shapes a CDR represents. ball_closed and saturated_always are
# caught by these and by no test against the made-from shape (docs/testing.md).
cedar_mutation(cdr_to_tir_test ball_closed "CdrToTir.CorrectForTheExtremeShapesTheCdrRepresents2D")
cedar_mutation(cdr_to_tir_test ball_closed "CdrToTir.CorrectForTheExtremeShapesTheCdrRepresents3D")
cedar_mutation(resample_test saturated_always "Resample.CorrectForTheExtremeShapesTheInputRepresents2D")
cedar_mutation(resample_test saturated_always "Resample.CorrectForTheExtremeShapesTheInputRepresents3D")
# The good build of each: every test the entries above rely on passes with no mutation.
foreach(t to_bir_test:ToBir.Dyadic* to_tir_test:ToTir.Dyadic*
          cdr_to_tir_test:CdrToTir.Dyadic*:CdrToTir.CorrectForTheExtreme*
          resample_test:Resample.DyadicBoundariesOnTheGrid2D:Resample.CorrectForTheExtreme*
          bir_to_cdr_test:BirToCdr.Dyadic*:BirToCdr.CorrectAndTightForItsShape3D
          tir_to_cdr_test:TirToCdr.ExtremeShapesExactly*:TirToCdr.DyadicBoundariesOnTheGrid2D:TirToCdr.CorrectForTheExtremeShapesTheTirRepresents2D
          cdr_to_mesh_test:CdrToMesh.KnownTopologies bir_to_mesh_test:BirToMesh.TestBall)
  string(FIND "${t}" ":" colon)
  string(SUBSTRING "${t}" 0 ${colon} exe)
  math(EXPR colon "${colon} + 1")
  string(SUBSTRING "${t}" ${colon} -1 filter)
  add_test(NAME sabotage.none.${exe} COMMAND ${exe}_mutant --gtest_filter=${filter})
  set_tests_properties(sabotage.none.${exe} PROPERTIES LABELS "unit;sabotage")
endforeach()

endif()  # NOT CEDAR_SANITIZE

# SPEC §8: the accuracy study — its metrics against hand-computed meshes, and a --quick run of
# `cedar experiment accuracy` (every file, the columns, finite values, the scaling of the errors).
cedar_test(accuracy_metrics_test SOURCES experiments/accuracy_metrics_test.cpp LIBS cedar_experiments)
cedar_test(accuracy_study_test SOURCES experiments/accuracy_study_test.cpp)
target_link_libraries(accuracy_study_test PRIVATE nlohmann_json::nlohmann_json)
target_compile_definitions(accuracy_study_test PRIVATE CEDAR_CLI_PATH="$<TARGET_FILE:cedar_cli>")
add_dependencies(accuracy_study_test cedar_cli)

# The byte manifest (DEVELOPERS "Deterministic"): every example made, converted, meshed and
# rendered by the CLI, each output's sha256 compared with tests/data/outputs.sha256.
add_test(NAME outputs_manifest
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/outputs_manifest.py
                 $<TARGET_FILE:cedar_cli> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/manifest)
set_tests_properties(outputs_manifest PROPERTIES LABELS "unit;manifest")

# Issue 19: bench/amdahl_profile.py --sched's split of a scheduler record, on a hand-worked one.
add_test(NAME AmdahlProfile.SchedSplitOfAHandWorkedRecord
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/bench/amdahl_profile_test.py)
set_tests_properties(AmdahlProfile.SchedSplitOfAHandWorkedRecord PROPERTIES LABELS "unit")

# ---- validators (issue 12): every file cedar writes, handed to its ecosystem's own tool ----
# Label "validators" (and "unit"). A validator whose tool is absent is skipped (exit 77) with a
# message naming the Debian package; scripts/install-deps.sh installs every one of them.
# Release build only: the ASan preset skips the label, so it does not build them either (CI
# budget; DEVELOPERS "CI budget").
if(NOT CEDAR_SANITIZE)
function(cedar_validator_skip name why)
  add_test(NAME validators.${name} COMMAND sh -c "echo 'SKIP: ${why}'; exit 77")
  set_tests_properties(validators.${name} PROPERTIES LABELS "unit;validators" SKIP_RETURN_CODE 77)
endfunction()
if(CEDAR_HAVE_OPENVDB)
  cedar_test(vdb_check_level_set_test SOURCES validators/vdb_check_level_set_test.cpp
             LABELS validators LIBS cedar_openvdb)
  target_compile_definitions(vdb_check_level_set_test PRIVATE CEDAR_CLI_PATH="$<TARGET_FILE:cedar_cli>")
  add_dependencies(vdb_check_level_set_test cedar_cli)
else()
  cedar_validator_skip(vdb_check_level_set "cedar is built without OpenVDB (libopenvdb-dev)")
endif()
# ITK (Debian: libinsighttoolkit5-dev), tests only: its NRRD and MetaImage readers load our
# exports. Located directly rather than with find_package(ITK): ITKConfig.cmake loads the targets
# of every installed module (GDCM's tools, HDF5, which needs the C language), and this one test
# needs seven libraries.
find_path(CEDAR_ITK_INCLUDE_DIR itkNrrdImageIO.h PATH_SUFFIXES ITK-5.4 ITK-5.3 ITK-5.2 ITK-5.1)
set(CEDAR_ITK_LIBRARIES)
if(CEDAR_ITK_INCLUDE_DIR)
  get_filename_component(_itk_dir "${CEDAR_ITK_INCLUDE_DIR}" NAME)  # ITK-5.2
  string(REPLACE "ITK-" "" _itk_version "${_itk_dir}")
  foreach(lib ITKIONRRD ITKIOMeta ITKIOImageBase ITKCommon itksys itkvnl_algo itkvnl)
    find_library(CEDAR_ITK_${lib} NAMES ${lib}-${_itk_version})
    if(CEDAR_ITK_${lib})
      list(APPEND CEDAR_ITK_LIBRARIES ${CEDAR_ITK_${lib}})
    else()
      set(CEDAR_ITK_INCLUDE_DIR CEDAR_ITK_INCLUDE_DIR-NOTFOUND)
    endif()
  endforeach()
endif()
if(CEDAR_ITK_INCLUDE_DIR)
  cedar_test(itk_reads_exports_test SOURCES validators/itk_reads_exports_test.cpp
             LABELS validators LIBS ${CEDAR_ITK_LIBRARIES})
  target_include_directories(itk_reads_exports_test SYSTEM PRIVATE ${CEDAR_ITK_INCLUDE_DIR})
else()
  cedar_validator_skip(itk_reads_exports "ITK's headers and libraries are absent (libinsighttoolkit5-dev)")
endif()
# The other validators are the tools' Python faces or command lines, run with /usr/bin/python3;
# each script exits 77 with a "SKIP: ..." line when its tool is absent. They read the images and
# meshes the fixture validators.make_meshes writes once (tests/validators/make_meshes.py).
set(CEDAR_VALIDATOR_MESHES ${CMAKE_CURRENT_BINARY_DIR}/validators/meshes)
add_test(NAME validators.make_meshes
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/validators/make_meshes.py
                 $<TARGET_FILE:cedar_cli> ${PROJECT_SOURCE_DIR} ${CEDAR_VALIDATOR_MESHES}
                 ${CEDAR_VALIDATOR_MESHES})
set_tests_properties(validators.make_meshes PROPERTIES LABELS "unit;validators"
                     FIXTURES_SETUP validator_meshes)
foreach(validator admesh_stl numpy_stl_reads_stl vtk_reads_meshes rsvg_renders_svg
                  matplotlib_reads_png)
  add_test(NAME validators.${validator}
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/validators/${validator}.py
                   $<TARGET_FILE:cedar_cli> ${PROJECT_SOURCE_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/validators/${validator} ${CEDAR_VALIDATOR_MESHES})
  set_tests_properties(validators.${validator} PROPERTIES LABELS "unit;validators"
                       SKIP_RETURN_CODE 77 FIXTURES_REQUIRED validator_meshes)
endforeach()
endif()  # NOT CEDAR_SANITIZE

# ---- issue 13: certified images of triangle meshes (tests/mesh_import, oracle: GMP rationals) ----
find_library(GMPXX_LIBRARY gmpxx REQUIRED)
cedar_test(mesh_to_image_test SOURCES mesh_import/mesh_to_image_test.cpp LONG LIBS ${GMPXX_LIBRARY})
# docs/mesh_import.md "Scan conversion": the new path against the hierarchical one, cell by cell.
cedar_test(scan_convert_test SOURCES mesh_import/scan_convert_test.cpp LONG LIBS ${GMPXX_LIBRARY})
target_include_directories(scan_convert_test PRIVATE ${PROJECT_SOURCE_DIR}/src)
# The restricted BVH of a window of chunks (--stream, cedar-mpi of thickened meshes) against the
# whole mesh's BVH, and windowed thickened conversions against the whole image.
cedar_test(bvh_test SOURCES mesh_import/bvh_test.cpp LIBS ${GMPXX_LIBRARY})
target_include_directories(bvh_test PRIVATE ${PROJECT_SOURCE_DIR}/src)
cedar_release_only(bvh_test Bvh.ThickenedWindowsGiveTheWholeImagesChunks)  # 2 s; ASan: 10+ s
# docs/mesh_import.md "Plane bound": the plain-double prefilter's bound against exact distances.
cedar_test(point_triangle_distance_test SOURCES mesh_import/point_triangle_distance_test.cpp LIBS ${GMPXX_LIBRARY})
target_include_directories(point_triangle_distance_test PRIVATE ${PROJECT_SOURCE_DIR}/src)
if(CEDAR_HAVE_OPENVDB)
  cedar_test(openvdb_903_test SOURCES mesh_import/openvdb_903_test.cpp LIBS cedar_openvdb ${GMPXX_LIBRARY})
endif()
if(LIB3MF_LIBRARY)
  cedar_test(threemf_test SOURCES mesh_import/threemf_test.cpp LIBS ${GMPXX_LIBRARY})
endif()
cedar_test(check_mesh_correct_test SOURCES mesh_import/check_mesh_correct_test.cpp LIBS ${GMPXX_LIBRARY})
# Issue 18, item 10: meshes whose faces lie on the grid (centres on the mesh, thresholds).
cedar_test(mesh_dyadic_test SOURCES mesh_import/mesh_dyadic_test.cpp LONG LIBS ${GMPXX_LIBRARY})
if(NOT CEDAR_SANITIZE)
  cedar_mutant_test(mesh_dyadic_test mesh_import/mesh_dyadic_test.cpp)
  target_link_libraries(mesh_dyadic_test_mutant PRIVATE ${GMPXX_LIBRARY})
  cedar_mutation(mesh_dyadic_test quantiser_tie "MeshDyadic.BoundariesOnTheGridAreCorrectCellByCell")
  add_test(NAME sabotage.none.mesh_dyadic_test COMMAND mesh_dyadic_test_mutant)
  set_tests_properties(sabotage.none.mesh_dyadic_test PROPERTIES LABELS "unit;sabotage")
endif()
cedar_test(make_mesh_cli_test SOURCES mesh_import/make_mesh_cli_test.cpp)
target_compile_definitions(make_mesh_cli_test PRIVATE CEDAR_CLI_PATH="$<TARGET_FILE:cedar_cli>")
add_dependencies(make_mesh_cli_test cedar_cli)
# Issue 16: certified print slices (docs/slices.md).
cedar_test(slice_test SOURCES slice/slice_test.cpp LONG)
cedar_test(layer_files_test SOURCES slice/layer_files_test.cpp)
target_compile_definitions(layer_files_test PRIVATE CEDAR_CLI_PATH="$<TARGET_FILE:cedar_cli>")
add_dependencies(layer_files_test cedar_cli)
add_test(NAME read_layer_svg
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/slice/read_layer_svg.py
                 $<TARGET_FILE:cedar_cli> ${PROJECT_SOURCE_DIR})
set_tests_properties(read_layer_svg PROPERTIES LABELS unit)
# The README's slice pictures are made by a script; it must keep working (rsvg-convert, python3).
add_test(NAME slice_pictures
         COMMAND bash ${PROJECT_SOURCE_DIR}/examples/slice_pictures.sh $<TARGET_FILE:cedar_cli>
                 ${CMAKE_CURRENT_BINARY_DIR}/slice_pictures)
set_tests_properties(slice_pictures PROPERTIES LABELS unit)

# Issue 17 item 3: cedar-mpi's tests, only when it is built (-DCEDAR_MPI=ON; tests/mpi).
if(CEDAR_MPI AND TARGET cedar_mpi)
  include(mpi/mpi_tests.cmake)
endif()

# Issue 14: the certificate of a mesh (mesh_bound, BoundField) against exact distances, a
# brute-force ε and the exact point–triangle distance (docs/mesh_bound.md).
cedar_test(mesh_bound_test SOURCES mesh/mesh_bound_test.cpp LONG LIBS ${GMPXX_LIBRARY})
# Issue 14: a planted defect in the certificate (the triangles' interior term dropped) must be
# caught by the ball test's brute-force ε at sampled points (docs/testing.md "Sabotage").
if(NOT CEDAR_SANITIZE)
  cedar_mutant_test(mesh_bound_test mesh/mesh_bound_test.cpp)
  target_link_libraries(mesh_bound_test_mutant PRIVATE ${GMPXX_LIBRARY})
  cedar_mutation(mesh_bound_test bound_vertices_only "MeshBound.TestBallEveryPointWithinTheBound")
  add_test(NAME sabotage.none.mesh_bound_test COMMAND mesh_bound_test_mutant
           --gtest_filter=MeshBound.TestBallEveryPointWithinTheBound)
  set_tests_properties(sabotage.none.mesh_bound_test PROPERTIES LABELS "unit;sabotage")
endif()

# ---- CI budget: single tests that run in the release build only (docs/testing.md) ----
# Each is the heaviest of a family whose smaller members still run under ASan.
cedar_release_only(shape_test Shape.WeakOperatorsKeepTheContract3D)
cedar_release_only(mesh_bound_test MeshBound.RandomCsgScenes MeshBound.TestBallEveryPointWithinTheBound
                   MeshBound.ReverseBoundOnTheTestBall)
cedar_release_only(cdr_to_mesh_test CdrToMesh.TestBallAtEverySizeAndWidth)
cedar_release_only(scan_convert_test
                   ScanConvert.SameValuesAsTheHierarchicalPathOnTheBenchIcosphereAndTheBracket)
cedar_release_only(render_test RenderFigures.ScriptMakesEveryFigure)
cedar_release_only(hardening_test Hardening.Bug6ResampledSurroundIsCertifiedOrRefused)
cedar_release_only(resample_test Resample.CsgScenesStayCorrect3D)
cedar_release_only(cli_test Cli.MadeImagesOfTheAnalyticExamplesAreValid)
# 69 s and 24 s under ASan: ExamplesGiveTheSameBytes streams through the CLI there, and
# ScanConvert.*ChunkFilters* covers the meshes' chunk filters (thickened too) in the library.
cedar_release_only(stream_test StreamMake.ThickenedMeshesGiveTheSameBytes
                   StreamMake.MeshesGiveTheSameBytes)
cedar_release_only(accuracy_study_test QuickStudy.TablesHaveTheColumnsAndFiniteValues
                   QuickStudy.ErrorsScaleAsSpec8Expects)
