# cmake -P script run by the package test: install, configure, build, run; any failure
# stops with FATAL_ERROR and the failing step's output.
if(NOT CONSUMER_BUILD_TYPE)
  set(CONSUMER_BUILD_TYPE Release)
endif()
foreach(variable MQRBF_BUILD_DIR CONSUMER_SOURCE_DIR FIRMWARE_CONSUMER_SOURCE_DIR WORK_DIR CXX_COMPILER)
  if(NOT DEFINED ${variable})
    message(FATAL_ERROR "install_and_consume.cmake: ${variable} is not set")
  endif()
endforeach()

function(step name)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE status OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT status EQUAL 0)
    message(FATAL_ERROR "${name} failed (${status}):\n${out}\n${err}")
  endif()
  set(step_output "${out}" PARENT_SCOPE)
endfunction()

file(REMOVE_RECURSE "${WORK_DIR}")
set(prefix "${WORK_DIR}/prefix")
step("install" ${CMAKE_COMMAND} --install "${MQRBF_BUILD_DIR}" --prefix "${prefix}")
foreach(installed
    include/mqrbf/evaluator.hpp include/mqrbf/planner/optimize.hpp bin/mqrbf
    lib/cmake/mqrbf/mqrbfConfig.cmake lib/cmake/mqrbf/mqrbfConfigVersion.cmake lib/cmake/mqrbf/mqrbfFirmwareTargets.cmake lib/cmake/mqrbf/mqrbfPlannerTargets.cmake)
  if(NOT EXISTS "${prefix}/${installed}")
    message(FATAL_ERROR "install: ${prefix}/${installed} is missing")
  endif()
endforeach()

# Only the prefix: the consumer must not see this build tree or its sources.
step("configure consumer" ${CMAKE_COMMAND} -S "${CONSUMER_SOURCE_DIR}" -B "${WORK_DIR}/build"
  -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_CXX_COMPILER=${CXX_COMPILER}
  -DCMAKE_BUILD_TYPE=${CONSUMER_BUILD_TYPE} "-DCMAKE_CXX_FLAGS=${CONSUMER_CXX_FLAGS}")
step("build consumer" ${CMAKE_COMMAND} --build "${WORK_DIR}/build" -j2)
step("run consumer" "${WORK_DIR}/build/consumer")
if(NOT step_output MATCHES "q\\(T\\) = 55 35\n" OR NOT step_output MATCHES "verified blob: [1-9][0-9]* bytes, safe to run\n"
   OR NOT step_output MATCHES "blob check: bad_magic")
  message(FATAL_ERROR "consumer printed something unexpected:\n${step_output}")
endif()
message(STATUS "consumer: ${step_output}")

# The firmware component alone, with every planner dependency made unfindable.
set(hidden "")
foreach(package Eigen3 yaml-cpp nlohmann_json NLopt Pagmo Boost)
  list(APPEND hidden -DCMAKE_DISABLE_FIND_PACKAGE_${package}=ON)
endforeach()
step("configure firmware consumer" ${CMAKE_COMMAND} -S "${FIRMWARE_CONSUMER_SOURCE_DIR}"
  -B "${WORK_DIR}/firmware_build" -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_CXX_COMPILER=${CXX_COMPILER}
  -DCMAKE_BUILD_TYPE=${CONSUMER_BUILD_TYPE} "-DCMAKE_CXX_FLAGS=${CONSUMER_CXX_FLAGS}" ${hidden})
step("build firmware consumer" ${CMAKE_COMMAND} --build "${WORK_DIR}/firmware_build" -j2)
step("run firmware consumer" "${WORK_DIR}/firmware_build/firmware_consumer")
if(NOT step_output MATCHES "blob check: bad_magic\nstatusword 0x0627: operation enabled\n")
  message(FATAL_ERROR "firmware consumer printed something unexpected:\n${step_output}")
endif()
message(STATUS "firmware consumer: ${step_output}")

# An unknown component is refused, as find_package's contract says.
file(WRITE "${WORK_DIR}/bad_component/CMakeLists.txt"
  "cmake_minimum_required(VERSION 3.25)\nproject(bad LANGUAGES CXX)\nfind_package(mqrbf 0.1 REQUIRED COMPONENTS gui)\n")
execute_process(COMMAND ${CMAKE_COMMAND} -S "${WORK_DIR}/bad_component" -B "${WORK_DIR}/bad_component/build"
  -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_CXX_COMPILER=${CXX_COMPILER} RESULT_VARIABLE status OUTPUT_QUIET ERROR_QUIET)
if(status EQUAL 0)
  message(FATAL_ERROR "find_package(mqrbf COMPONENTS gui) succeeded")
endif()

step("installed tool" "${prefix}/bin/mqrbf" --version)
