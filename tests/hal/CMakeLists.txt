# The HAL: unit tests of the doubles and the kernel-free parts of the Linux backend,
# and integration tests against real SocketCAN (label vcan, see cmake/VcanTests.cmake).
include(VcanTests)

add_executable(mqrbf_hal_tests
  can_frame_test.cpp
  manual_clock_test.cpp
  memory_bus_test.cpp
  posix_clock_test.cpp
  socketcan_frames_test.cpp
  tx_backoff_test.cpp)
target_link_libraries(mqrbf_hal_tests PRIVATE mqrbf::hal_testing mqrbf::hal_linux GTest::gtest_main)
mqrbf_set_warnings(mqrbf_hal_tests)
gtest_discover_tests(mqrbf_hal_tests DISCOVERY_TIMEOUT 60)

add_executable(mqrbf_hal_vcan_tests socketcan_vcan_test.cpp)
target_link_libraries(mqrbf_hal_vcan_tests PRIVATE mqrbf::hal_linux GTest::gtest_main)
mqrbf_set_warnings(mqrbf_hal_vcan_tests)
mqrbf_add_vcan_test(NAME hal_socketcan COMMAND $<TARGET_FILE:mqrbf_hal_vcan_tests>)
