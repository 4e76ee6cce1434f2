# The controller-side code: kernels, basis evaluation, fixed point, the blob parser and
# the evaluator. Templates live in the headers; the parser is compiled here. The host
# links this very library, so that it verifies with the code the target runs.
add_library(mqrbf_firmware STATIC
  src/blob.cpp)
add_library(mqrbf::firmware ALIAS mqrbf_firmware)
target_include_directories(mqrbf_firmware PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_compile_features(mqrbf_firmware PUBLIC cxx_std_20)
# Firmware rules: no exceptions, no RTTI, in every build (host or target).
target_compile_options(mqrbf_firmware PRIVATE -fno-exceptions -fno-rtti)
if(COMMAND mqrbf_set_warnings)
  mqrbf_set_warnings(mqrbf_firmware)
endif()

# The control loop and the drive protocol (docs/can-protocol.md): they talk to the bus
# and the clock only through the HAL interfaces.
target_sources(mqrbf_firmware PRIVATE
  src/bus_load.cpp
  src/control_loop.cpp
  src/drive_protocol.cpp
  src/drive_units.cpp
  src/stop_ramp.cpp)
target_link_libraries(mqrbf_firmware PUBLIC mqrbf::hal)
