# posegraph_add_test(NAME source.cpp... [LABELS l...]) — one line per test program.
function(posegraph_add_test name)
  cmake_parse_arguments(ARG "" "" "LABELS;LIBS" ${ARGN})
  add_executable(${name} ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE posegraph_algo posegraph_flags GTest::gtest_main ${ARG_LIBS})
  target_compile_definitions(${name} PRIVATE
    POSEGRAPH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${ARG_LABELS}")
endfunction()
