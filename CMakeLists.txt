cmake_minimum_required(VERSION 3.25)
project(mqrbf VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")

# Two builds of the same sources (default and debug presets) run in every test run, on
# two cores: ccache, where installed, keeps the second and every later one short.
find_program(MQRBF_CCACHE ccache)
if(MQRBF_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${MQRBF_CCACHE}")
endif()
include(Warnings)
include(Sanitizers)

# Executables land in build/bin so that the tool is always build/bin/mqrbf.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")

# A cross build (the cortex-m4f preset) builds only what runs on the controller:
# firmware/ and its example image. The host dependencies below are not needed there.
if(CMAKE_CROSSCOMPILING)
  add_subdirectory(firmware)
  add_subdirectory(hal)  # the CanBus/Clock interfaces and doubles, checked to build for the target
  add_subdirectory(firmware/examples)
  return()
endif()

option(MQRBF_BUILD_TESTS "Build the GoogleTest suites" ON)
option(MQRBF_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(MQRBF_BUILD_FUZZERS "Build the libFuzzer targets (clang, always with ASan and UBSan)" ON)

# Every dependency is a Debian package (scripts/setup.sh installs them); nothing is
# downloaded at build time.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(NLopt REQUIRED)
find_package(Pagmo REQUIRED)
if(MQRBF_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(MQRBF_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

# firmware/ is the code that runs on the controller; everything else links it.
add_subdirectory(firmware)
add_subdirectory(hal)
add_subdirectory(host_tools)
add_subdirectory(examples/api)  # planning from C++ code, no task file
include(cmake/Install.cmake)     # cmake --install: headers, libraries, tool, find_package(mqrbf)

if(MQRBF_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(MQRBF_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
