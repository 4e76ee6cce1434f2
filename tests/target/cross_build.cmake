# Configures and builds the cortex-m4f preset in its own binary directory: the
# firmware headers with -Werror, and the example image (whose link step fails on
# forbidden symbols and prints the section sizes).
#   cmake -DSOURCE_DIR=… -DBINARY_DIR=… -P cross_build.cmake
execute_process(
  COMMAND "${CMAKE_COMMAND}" -S "${SOURCE_DIR}" --preset cortex-m4f -B "${BINARY_DIR}"
  COMMAND_ERROR_IS_FATAL ANY)
execute_process(
  COMMAND "${CMAKE_COMMAND}" --build "${BINARY_DIR}" -j2
  COMMAND_ERROR_IS_FATAL ANY)
