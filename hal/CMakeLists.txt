# Hardware abstraction: the interfaces the control loop talks to (CanBus, Clock), their
# Linux implementations, and the in-memory doubles for unit tests.
#
#   mqrbf::hal          interfaces, header-only, firmware-clean (no heap, exceptions, RTTI)
#   mqrbf::hal_testing  MemoryBus and ManualClock, header-only, firmware-clean
#   mqrbf::hal_linux    SocketCanBus and PosixClock (Linux only)

add_library(mqrbf_hal INTERFACE)
add_library(mqrbf::hal ALIAS mqrbf_hal)
target_include_directories(mqrbf_hal INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_compile_features(mqrbf_hal INTERFACE cxx_std_20)

add_library(mqrbf_hal_testing INTERFACE)
add_library(mqrbf::hal_testing ALIAS mqrbf_hal_testing)
target_include_directories(mqrbf_hal_testing INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/testing/include>)
target_link_libraries(mqrbf_hal_testing INTERFACE mqrbf::hal)

if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
  add_library(mqrbf_hal_linux
    linux/src/posix_clock.cpp
    linux/src/socketcan_bus.cpp
    linux/src/socketcan_frames.cpp)
  add_library(mqrbf::hal_linux ALIAS mqrbf_hal_linux)
  target_include_directories(mqrbf_hal_linux PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/linux/include>)
  target_link_libraries(mqrbf_hal_linux PUBLIC mqrbf::hal)
  mqrbf_set_warnings(mqrbf_hal_linux)
endif()

# Proof that the firmware-facing headers build under firmware's rules.
add_library(mqrbf_hal_firmware_clean STATIC check/firmware_clean.cpp)
target_link_libraries(mqrbf_hal_firmware_clean PRIVATE mqrbf::hal_testing)
target_compile_options(mqrbf_hal_firmware_clean PRIVATE -fno-exceptions -fno-rtti)
mqrbf_set_warnings(mqrbf_hal_firmware_clean)
