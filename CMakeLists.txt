cmake_minimum_required(VERSION 3.25)
project(mqrbf VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(Warnings)
include(Sanitizers)

# Executables land in build/bin so that the tool is always build/bin/mqrbf.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")

option(MQRBF_BUILD_TESTS "Build the GoogleTest suites" ON)
option(MQRBF_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)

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

if(MQRBF_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(MQRBF_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
