# The controller-side code. Header-only for now (kernels and basis evaluation,
# templated on the scalar type); the host links the very same headers.
add_library(mqrbf_firmware INTERFACE)
add_library(mqrbf::firmware ALIAS mqrbf_firmware)
target_include_directories(mqrbf_firmware INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_compile_features(mqrbf_firmware INTERFACE cxx_std_20)
