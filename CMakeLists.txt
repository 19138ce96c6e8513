cmake_minimum_required(VERSION 3.25)
project(swingspin
  VERSION 0.1.0
  DESCRIPTION "Quaternion analysis of anatomical movement, and a rig that drives a shoulder model"
  LANGUAGES CXX)

# Options ------------------------------------------------------------------
option(SWINGSPIN_WERROR "Treat compiler warnings as errors" OFF)
option(SWINGSPIN_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SWINGSPIN_BUILD_TESTS "Build the GoogleTest suite" ON)
option(SWINGSPIN_BUILD_BENCHMARKS "Build the Google Benchmark programs (not part of the tests)" ON)
option(SWINGSPIN_LINT_TESTS "Register the format and clang-tidy checks as tests" ON)
option(SWINGSPIN_PYTHON
  "Build the Python module swingspin (apps/python; Debian's python3, pybind11, numpy)" ON)
option(SWINGSPIN_FUZZ
  "Build the libFuzzer targets of tests/fuzz (clang; every target instrumented for coverage)" OFF)
if(SWINGSPIN_FUZZ AND NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "SWINGSPIN_FUZZ needs clang (libFuzzer): configure with the fuzz preset, "
                      "or -DCMAKE_CXX_COMPILER=clang++ (Debian: clang, libclang-rt-14-dev)")
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Every executable lands in build/bin (the CLI is build/bin/swingspin).
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)

find_program(SWINGSPIN_CCACHE ccache)
if(SWINGSPIN_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  # base_dir: paths inside the checkout are hashed relative to the build
  # directory, so a second clone (CI's) reuses the first one's objects.
  # nohashdir: trees built with debug information (asan, fuzz) would
  # otherwise hash the build directory too, and a second clone would miss
  # every object (the debug information then names the first clone's
  # folder, which only a debugger sees).
  set(CMAKE_CXX_COMPILER_LAUNCHER
      ${CMAKE_COMMAND} -E env CCACHE_BASEDIR=${PROJECT_SOURCE_DIR} CCACHE_NOHASHDIR=true
      ${SWINGSPIN_CCACHE})
endif()

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(GNUInstallDirs)
# Where an installed program finds its data (share/swingspin: rig files,
# sequences, firmware images), relative to its own folder (bin).
file(RELATIVE_PATH SWINGSPIN_DATA_FROM_BIN ${CMAKE_INSTALL_FULL_BINDIR}
     ${CMAKE_INSTALL_FULL_DATADIR}/swingspin)
include(SwingspinTargets)

# Dependencies (Debian 12 packages; tools/setup installs them) --------------
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(PkgConfig REQUIRED)
# Hardware libraries, found now so that a missing one shows at configure time;
# the drivers layer links them.
pkg_check_modules(LIBSERIALPORT REQUIRED IMPORTED_TARGET libserialport)
pkg_check_modules(HIDAPI REQUIRED IMPORTED_TARGET hidapi-hidraw)
pkg_check_modules(LIBGPIODCXX REQUIRED IMPORTED_TARGET libgpiodcxx)

add_subdirectory(core)
# The AVR firmware of the microcontroller bridge (built with avr-gcc when
# present) and the wire protocol it shares with the host (the drivers and
# the simulator link it).
add_subdirectory(firmware_bridge)
add_subdirectory(drivers)
add_subdirectory(sim)
add_subdirectory(apps)
# `swingspin sim --firmware` runs the images: build them with the binary.
if(TARGET swingspin_firmware AND TARGET swingspin::firmware_sim)
  add_dependencies(swingspin swingspin_firmware)
endif()

# cmake --install: libraries, headers, the program and its data, the
# package files (find_package(swingspin), swingspin.pc).
include(SwingspinInstall)

if(SWINGSPIN_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
