# libFuzzer targets for every parser of outside input (issue 10). Built only with
# -DPOSEGRAPH_FUZZ=ON and clang, in a build folder of their own: scripts/fuzz.sh does both.
# Each target links the project's libraries, which POSEGRAPH_FUZZ compiles with
# -fsanitize=fuzzer-no-link,address,undefined (see the top-level CMakeLists.txt).
function(posegraph_add_fuzzer name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARGN} posegraph_flags)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set_property(GLOBAL APPEND PROPERTY POSEGRAPH_FUZZERS ${name})
endfunction()

posegraph_add_fuzzer(fuzz_bvh posegraph_mocap)
posegraph_add_fuzzer(fuzz_graph posegraph_graph)
posegraph_add_fuzzer(fuzz_graph_sealed posegraph_graph)
posegraph_add_fuzzer(fuzz_camera posegraph_vision)
posegraph_add_fuzzer(fuzz_segment posegraph_vision)
posegraph_add_fuzzer(fuzz_daemon_config posegraph_daemon)
posegraph_add_fuzzer(fuzz_modbus posegraph_modbus)

get_property(_all GLOBAL PROPERTY POSEGRAPH_FUZZERS)
add_custom_target(fuzzers DEPENDS ${_all})
