# The installed package as a downstream project meets it: `cmake --install` of this build
# into a fresh prefix, then a tiny project (consumer/) configured with find_package(mqrbf),
# built and run against that prefix only (label `package`).
add_test(NAME package.install_and_consume
  COMMAND ${CMAKE_COMMAND}
    -DMQRBF_BUILD_DIR=${PROJECT_BINARY_DIR}
    -DCONSUMER_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_and_consume
    -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/install_and_consume.cmake)
set_tests_properties(package.install_and_consume PROPERTIES LABELS package TIMEOUT 900)
