cmake_minimum_required(VERSION 3.25)
project(rampart VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")

option(RAMPART_BUILD_TESTS "Build the test suite" ON)
option(RAMPART_BUILD_BENCHMARKS "Build the benchmark programs" ON)
set(RAMPART_SDPLIB_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared/sdplib"
    CACHE PATH "SDPLIB folder read in place by tests and benchmarks")

include(GNUInstallDirs)
include(RampartLibrary)

# Dependencies: Debian packages only (deps/debian-packages.txt).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
# NLopt's C++ package (libnlopt-cxx-dev) installs NLoptConfig.cmake under cmake/nlopt_cxx/,
# beside the C one under cmake/nlopt/: point the search at the C++ one first.
find_package(NLopt REQUIRED CONFIG
  HINTS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/nlopt_cxx /usr/lib/cmake/nlopt_cxx)
if(NOT TARGET NLopt::nlopt_cxx)
  message(FATAL_ERROR "NLopt C++ (NLopt::nlopt_cxx, Debian libnlopt-cxx-dev) not found; found ${NLopt_DIR}")
endif()
find_package(fmt REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(CHOLMOD REQUIRED)
find_package(Threads REQUIRED)

add_compile_options(-Wall -Wextra -Wno-unused-parameter)

# Sanitizer and fuzzing builds (docs/reliability.md, "Sanitizer build"): a build folder of
# their own with clang (tools/sanitize.sh, tools/fuzz.sh). RAMPART_SANITIZE builds everything
# with ASan + UBSan, every report fatal; RAMPART_FUZZ adds the libFuzzer harnesses of
# tests/fuzz and instruments the libraries they read through for them
# (-fsanitize=fuzzer-no-link, set in tests/fuzz/CMakeLists.txt on those libraries only, not
# on the unit tests or the libraries no harness links), so one build serves the unit tests
# and the harnesses.
option(RAMPART_SANITIZE "Build everything with -fsanitize=address,undefined" OFF)
option(RAMPART_FUZZ "Build the libFuzzer harnesses of tests/fuzz (clang; implies RAMPART_SANITIZE)" OFF)
if(RAMPART_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "RAMPART_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  set(RAMPART_SANITIZE ON)
endif()
if(RAMPART_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
# Unity builds (docs/decisions.md, "Unity builds"): CMake compiles the sources of each
# target in batches of RAMPART_UNITY_BATCH files as one translation unit. Most of a TU's
# compile time is spent on the same Eigen, fmt and JSON headers, so batching cuts a clean
# build by about a third, which is what keeps CI inside its budget. File-local names
# (anonymous namespaces, static functions) must therefore be unique within a target.
# It is the default for a build without a compiler cache (a clean build, as in CI); with a
# launcher such as ccache the default is file by file, which rebuilds and caches less after
# an edit. -DRAMPART_UNITY_BUILD=ON|OFF decides either way.
set(rampart_unity_default ON)
if(CMAKE_CXX_COMPILER_LAUNCHER)
  set(rampart_unity_default OFF)
endif()
option(RAMPART_UNITY_BUILD "Compile each target in batches of source files (unity build)" ${rampart_unity_default})
set(RAMPART_UNITY_BATCH 8 CACHE STRING "Source files per unity batch")
set(CMAKE_UNITY_BUILD ${RAMPART_UNITY_BUILD})
set(CMAKE_UNITY_BUILD_BATCH_SIZE ${RAMPART_UNITY_BATCH})
set(RAMPART_ARCH_FLAGS "-march=x86-64-v2" CACHE STRING "Target ISA flags (kept portable)")

add_subdirectory(io)
add_subdirectory(model)
add_subdirectory(sumo)
add_subdirectory(design)
add_subdirectory(verify)
add_subdirectory(sweep)
add_subdirectory(cli)

if(RAMPART_BUILD_TESTS)
  enable_testing()
  find_package(Boost 1.74 REQUIRED COMPONENTS unit_test_framework)
  add_subdirectory(tests)
endif()
if(RAMPART_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()

# Install and the exported CMake package: find_package(rampart) gives rampart:: targets.
include(CMakePackageConfigHelpers)
install(DIRECTORY include/rampart DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT rampartTargets NAMESPACE rampart::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/rampart)
configure_package_config_file(cmake/rampartConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/rampartConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/rampart)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/rampartConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/rampartConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/rampartConfigVersion.cmake
              cmake/FindCHOLMOD.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/rampart)
