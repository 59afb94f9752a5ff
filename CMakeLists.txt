cmake_minimum_required(VERSION 3.25)
project(cedar VERSION 0.1.0 DESCRIPTION "Clipped signed Euclidean distance representation of shapes"
        LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(CEDAR_BUILD_TESTS "Build the GoogleTest suite" ON)
option(CEDAR_BUILD_BENCH "Build the Google Benchmark programs in bench/" ON)
option(CEDAR_BUILD_FUZZ "Build the libFuzzer targets in fuzz/ (needs clang)" OFF)
# The fuzz preset builds the library and the readers' targets only (clang 14 crashes on
# apps/cedar/render_command.cpp with the fuzzer instrumentation; the CLI is tested by gcc builds).
option(CEDAR_BUILD_CLI "Build the cedar command line and the accuracy study" ON)
option(CEDAR_WERROR "Treat compiler warnings as errors" OFF)
# Issue 17: cedar-mpi, `make` across MPI processes (apps/cedar-mpi, docs/mpi.md; OpenMPI).
option(CEDAR_MPI "Build cedar-mpi (needs MPI; the release preset turns it on)" OFF)
option(CEDAR_SANITIZE "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Warnings for every target of the project.
add_library(cedar_warnings INTERFACE)
# -Wno-missing-field-initializers: options structs are meant to be written with designated
# initializers ({.seed = 7}, {.exec = {.threads = 2}}); g++ 12 warns about every member left out.
target_compile_options(cedar_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                       -Wnon-virtual-dtor -Wcast-align -Woverloaded-virtual -Wimplicit-fallthrough
                       -Wno-missing-field-initializers)
if(CEDAR_WERROR)
  target_compile_options(cedar_warnings INTERFACE -Werror)
endif()

# Certified arithmetic (SPEC §1) relies on the rounding mode: the compiler must not fold
# -((-a)*b) into a*b, nor evaluate constant expressions in round-to-nearest, nor contract
# a*b+c into an fma (which would make results differ between machines); sqrt compiles to the
# bare instruction (no errno branch). Every target that
# runs interval kernels gets these flags; see docs/decisions.md "Rounding technique".
add_library(cedar_fp INTERFACE)
target_compile_options(cedar_fp INTERFACE -frounding-math -fno-fast-math -ffp-contract=off
                       -fno-math-errno)

if(CEDAR_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(TBB REQUIRED)
include(cmake/OpenVDB.cmake)

configure_file(include/cedar/version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/cedar/version.hpp @ONLY)

if(CEDAR_BUILD_TESTS)
  enable_testing()
endif()

add_subdirectory(src)
if(CEDAR_BUILD_CLI)
  add_subdirectory(experiments)
  add_subdirectory(apps/cedar)
  if(CEDAR_MPI)
    add_subdirectory(apps/cedar-mpi)
  endif()
endif()
if(NOT CEDAR_LIBRARY_PART STREQUAL "readers")  # the examples need the whole library
  add_subdirectory(examples)
endif()

# Issue 10 parts 3-4: install rules (find_package(cedar), cmake/Install.cmake) and the Python
# module `cedar` (python/, built into build/<preset>/python/cedar/).
include(cmake/Install.cmake)
add_subdirectory(python)

if(CEDAR_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(CEDAR_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(CEDAR_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
