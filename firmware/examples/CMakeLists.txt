# Cross build only (the cortex-m4f preset, cmake/toolchains/arm-none-eabi.cmake).

# Every firmware header compiled on its own for the target with the project's
# warnings (-Werror): each must be self-contained and warning-free on a 32-bit,
# single-precision-FPU, newlib-nano target, not just on the host.
file(GLOB firmware_headers CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/firmware/include/mqrbf/*.hpp")
set(header_check_sources "")
foreach(header IN LISTS firmware_headers)
  get_filename_component(header_name "${header}" NAME)
  set(source "${CMAKE_CURRENT_BINARY_DIR}/header_check/${header_name}.cpp")
  file(CONFIGURE OUTPUT "${source}" CONTENT "#include \"mqrbf/${header_name}\"\n")
  list(APPEND header_check_sources "${source}")
endforeach()
add_library(mqrbf_firmware_header_check OBJECT ${header_check_sources})
target_link_libraries(mqrbf_firmware_header_check PRIVATE mqrbf::firmware)
mqrbf_set_warnings(mqrbf_firmware_header_check)

# The example image: startup, semihosting console, and the evaluation loop over the
# trajectory blobs flashed next to it (main.cpp, cmake/RunOnQemu.cmake).
set(linker_script "${CMAKE_CURRENT_SOURCE_DIR}/mps2_an386.ld")
add_executable(mqrbf_m4f_example main.cpp console.cpp semihosting.cpp startup.cpp)
set_target_properties(mqrbf_m4f_example PROPERTIES SUFFIX ".elf" LINK_DEPENDS "${linker_script}")
target_link_libraries(mqrbf_m4f_example PRIVATE mqrbf::firmware)
# Our own Reset_Handler replaces newlib's crt0 (startup.cpp says why).
target_link_options(mqrbf_m4f_example PRIVATE -nostartfiles "-T${linker_script}"
                    "-Wl,-Map=$<TARGET_FILE_DIR:mqrbf_m4f_example>/mqrbf_m4f_example.map")
mqrbf_set_warnings(mqrbf_m4f_example)

# The build fails if the image links the heap, operator new/delete or exception
# support, and prints its .text/.data/.bss sizes.
add_custom_command(TARGET mqrbf_m4f_example POST_BUILD
  COMMAND "${CMAKE_COMMAND}" -DIMAGE=$<TARGET_FILE:mqrbf_m4f_example> -DNM=${MQRBF_TARGET_NM}
          -DSIZE=${MQRBF_TARGET_SIZE} -P "${PROJECT_SOURCE_DIR}/cmake/CheckFirmwareImage.cmake"
  VERBATIM)
