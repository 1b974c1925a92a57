cmake_minimum_required(VERSION 3.20)
project(vdb_nuoffset VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(NUOFFSET_BUILD_TESTS "Build the test suite" ON)
option(NUOFFSET_BUILD_BENCH "Build the benchmark program" ON)
option(NUOFFSET_SANITIZE "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(NUOFFSET_FUZZ "Build only the libFuzzer targets of the parsers (needs clang)" OFF)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(NuoffsetDependencies)
include(NuoffsetPch)

add_compile_options(-Wall -Wextra)
if(NUOFFSET_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

if(NUOFFSET_FUZZ)
  # A separate, small build: the parsers and the fuzz targets, instrumented for libFuzzer.
  add_subdirectory(fuzz)
  return()
endif()

# MPI (Debian's OpenMPI) is optional: with it, `mpirun ... vdb_nuoffset job` spreads a job's
# parts over ranks, and the tests run a job through mpirun.
find_package(MPI COMPONENTS CXX QUIET)
add_subdirectory(src)
add_subdirectory(tools/vdb_nuoffset)
if(NUOFFSET_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(NUOFFSET_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
