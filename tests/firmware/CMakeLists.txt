# The firmware's blob parser, evaluator and fixed point, and the host's export, inspect
# and verify that stand on them.
add_executable(mqrbf_firmware_tests
  blob_test.cpp
  config_test.cpp
  evaluator_test.cpp
  fixed_point_test.cpp)
target_link_libraries(mqrbf_firmware_tests PRIVATE mqrbf::export GTest::gtest_main)
target_include_directories(mqrbf_firmware_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(mqrbf_firmware_tests PRIVATE MQRBF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
mqrbf_set_warnings(mqrbf_firmware_tests)
gtest_discover_tests(mqrbf_firmware_tests DISCOVERY_TIMEOUT 60)

# The firmware built without the Gaussian and the fixed-point formats (config.hpp):
# their blobs are refused by name. Its own library, so that nothing here links the
# full configuration's.
mqrbf_add_firmware_library(mqrbf_firmware_config_test KERNELS mq imq iq FORMATS f64 f32)
add_executable(mqrbf_firmware_config_tests config_test.cpp)
target_link_libraries(mqrbf_firmware_config_tests PRIVATE mqrbf_firmware_config_test GTest::gtest_main)
target_compile_definitions(mqrbf_firmware_config_tests PRIVATE MQRBF_TEST_RESTRICTED_CONFIG)
mqrbf_set_warnings(mqrbf_firmware_config_tests)
gtest_discover_tests(mqrbf_firmware_config_tests TEST_PREFIX restricted. DISCOVERY_TIMEOUT 60)

# export / inspect / verify as a user runs them.
add_executable(mqrbf_blob_cli_tests blob_cli_test.cpp)
target_link_libraries(mqrbf_blob_cli_tests PRIVATE GTest::gtest_main)
target_include_directories(mqrbf_blob_cli_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # cli_support.hpp
target_compile_definitions(mqrbf_blob_cli_tests PRIVATE
  MQRBF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  MQRBF_TOOL="$<TARGET_FILE:mqrbf>")
add_dependencies(mqrbf_blob_cli_tests mqrbf)
mqrbf_set_warnings(mqrbf_blob_cli_tests)
gtest_discover_tests(mqrbf_blob_cli_tests DISCOVERY_TIMEOUT 60)

# The parser's fuzz target (tests/fuzz), run by ctest for a bounded time.
if(MQRBF_BUILD_FUZZERS)
  add_subdirectory(${PROJECT_SOURCE_DIR}/tests/fuzz ${CMAKE_CURRENT_BINARY_DIR}/fuzz)
endif()

# The same fixed-point tests on the code path of a target without 128-bit integers
# (a Cortex-M4): 64 × 64-bit products and 128/64 divisions from 32-bit pieces.
add_executable(mqrbf_fixed_point_portable_tests fixed_point_test.cpp)
target_link_libraries(mqrbf_fixed_point_portable_tests PRIVATE mqrbf::firmware GTest::gtest_main)
target_compile_definitions(mqrbf_fixed_point_portable_tests PRIVATE MQRBF_FIXED_NO_INT128)
mqrbf_set_warnings(mqrbf_fixed_point_portable_tests)
gtest_discover_tests(mqrbf_fixed_point_portable_tests TEST_PREFIX portable. DISCOVERY_TIMEOUT 60)
