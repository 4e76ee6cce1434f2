# What a user sees: sampling, plots, the ROS 2 YAML, the C++ API example, and user text
# escaped for every language it reaches.
add_executable(mqrbf_ux_tests bad_input_test.cpp convention_test.cpp escape_test.cpp figures_test.cpp hostile_text_test.cpp progress_test.cpp
  sampling_test.cpp ux_cli_test.cpp)
target_link_libraries(mqrbf_ux_tests PRIVATE mqrbf::planner mqrbf::export yaml-cpp nlohmann_json::nlohmann_json GTest::gtest_main)
target_include_directories(mqrbf_ux_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # test_support.hpp
target_compile_definitions(mqrbf_ux_tests PRIVATE
  MQRBF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  MQRBF_TOOL="$<TARGET_FILE:mqrbf>"
  MQRBF_API_EXAMPLE="$<TARGET_FILE:mqrbf_plan_from_code>"
  MQRBF_CXX="${CMAKE_CXX_COMPILER}")  # compiles generated literals and headers
add_dependencies(mqrbf_ux_tests mqrbf mqrbf_plan_from_code)
mqrbf_set_warnings(mqrbf_ux_tests)
gtest_discover_tests(mqrbf_ux_tests DISCOVERY_TIMEOUT 60)

# mqrbf verify: the safety report, as a library check and as the command.
add_executable(mqrbf_verify_tests verify_test.cpp)
target_link_libraries(mqrbf_verify_tests PRIVATE mqrbf::export nlohmann_json::nlohmann_json GTest::gtest_main)
target_include_directories(mqrbf_verify_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(mqrbf_verify_tests PRIVATE
  MQRBF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  MQRBF_TOOL="$<TARGET_FILE:mqrbf>")
add_dependencies(mqrbf_verify_tests mqrbf)
mqrbf_set_warnings(mqrbf_verify_tests)
gtest_discover_tests(mqrbf_verify_tests DISCOVERY_TIMEOUT 60)

# The exit-status contract under a few hundred seeded mutations of every input format
# (tests/ux/mutation_test.cpp; MQRBF_MUTATION_CASES, MQRBF_MUTATION_SEED).
add_executable(mqrbf_mutation_tests mutation_test.cpp)
target_link_libraries(mqrbf_mutation_tests PRIVATE GTest::gtest_main)
target_include_directories(mqrbf_mutation_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(mqrbf_mutation_tests PRIVATE
  MQRBF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  MQRBF_TOOL="$<TARGET_FILE:mqrbf>")
add_dependencies(mqrbf_mutation_tests mqrbf)
mqrbf_set_warnings(mqrbf_mutation_tests)
gtest_discover_tests(mqrbf_mutation_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS fuzz TIMEOUT 900)
