# Planning from C++ code: a task built in code, optimised, sampled. Built with the
# default build (bin/mqrbf_plan_from_code); tests/ux runs it and checks what it prints.
add_executable(mqrbf_plan_from_code plan_from_code.cpp)
target_link_libraries(mqrbf_plan_from_code PRIVATE mqrbf::planner)
mqrbf_set_warnings(mqrbf_plan_from_code)
