# The planner library: task files, interpolation, analysis.
add_library(mqrbf_planner
  src/analysis.cpp
  src/comparison.cpp
  src/escape.cpp
  src/files.cpp
  src/interpolation.cpp
  src/optimize.cpp
  src/pareto.cpp
  src/plan_file.cpp
  src/safety.cpp
  src/splines.cpp
  src/task.cpp
  src/text_format.cpp)
add_library(mqrbf::planner ALIAS mqrbf_planner)
target_include_directories(mqrbf_planner PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(mqrbf_planner PUBLIC mqrbf::firmware Eigen3::Eigen PRIVATE yaml-cpp nlohmann_json::nlohmann_json NLopt::nlopt Pagmo::pagmo)
mqrbf_set_warnings(mqrbf_planner)

# The command-line tool, build/bin/mqrbf.
add_executable(mqrbf
  cli/main.cpp
  cli/task_options.cpp
  cli/analyze_command.cpp
  cli/compare_command.cpp
  cli/pareto_command.cpp
  cli/plan_command.cpp
  cli/progress.cpp
  cli/report.cpp
  cli/input_kind.cpp
  cli/units.cpp)
target_link_libraries(mqrbf PRIVATE mqrbf::planner CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(mqrbf PRIVATE MQRBF_VERSION="${PROJECT_VERSION}")
mqrbf_set_warnings(mqrbf)

# Plan → trajectory blob / C++ header, and its verification with the firmware's own
# evaluator in the target's number format (the safety report is in the planner: plan
# certifies with it too).
add_library(mqrbf_export src/export.cpp src/verified_blob.cpp)
add_library(mqrbf::export ALIAS mqrbf_export)
target_link_libraries(mqrbf_export PUBLIC mqrbf::planner)
mqrbf_set_warnings(mqrbf_export)
target_sources(mqrbf PRIVATE
  cli/blob_report.cpp
  cli/export_command.cpp
  cli/inspect_command.cpp
  cli/verify_command.cpp)
target_link_libraries(mqrbf PRIVATE mqrbf::export)

# Fixed-rate sampling and the ROS 2 trajectory YAML (library), the sample and plot
# commands and their gnuplot driver (tool).
target_sources(mqrbf_planner PRIVATE src/sampling.cpp src/ros_export.cpp src/blob_evaluator.cpp)
target_sources(mqrbf PRIVATE
  cli/figures.cpp
  cli/gnuplot.cpp
  cli/plot_command.cpp
  cli/sample_command.cpp)

# Simulated CiA 402 drives (library: `mqrbf drive-sim` and unit tests). Only the HAL
# interfaces: nothing from firmware/, so that it checks the controller's CANopen master
# independently.
add_library(mqrbf_drive_sim
  src/drive_sim.cpp
  src/sim/drive_node.cpp
  src/sim/object_dictionary.cpp)
add_library(mqrbf::drive_sim ALIAS mqrbf_drive_sim)
target_include_directories(mqrbf_drive_sim PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(mqrbf_drive_sim PUBLIC mqrbf::hal)
mqrbf_set_warnings(mqrbf_drive_sim)

# The bus configuration file of `mqrbf run` (docs/bus-config.md).
add_library(mqrbf_run src/bus_config.cpp src/yaml_fields.cpp)
add_library(mqrbf::run ALIAS mqrbf_run)
target_include_directories(mqrbf_run PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(mqrbf_run PUBLIC mqrbf::firmware PRIVATE yaml-cpp)
mqrbf_set_warnings(mqrbf_run)

# The Linux controller and the simulated drives on SocketCAN: mqrbf run, mqrbf drive-sim.
target_sources(mqrbf PRIVATE
  cli/can_options.cpp
  cli/drive_sim_command.cpp
  cli/run_command.cpp)
target_link_libraries(mqrbf PRIVATE mqrbf::drive_sim mqrbf::run mqrbf::hal_linux)
