# A downstream project: nothing but the installed mqrbf package.
cmake_minimum_required(VERSION 3.25)
project(mqrbf_consumer LANGUAGES CXX)

find_package(mqrbf 0.1 REQUIRED)

add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE mqrbf::firmware mqrbf::planner mqrbf::export)
