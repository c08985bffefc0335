add_executable(bench_pipeline bench_pipeline.cpp)
target_link_libraries(bench_pipeline PRIVATE posegraph_algo posegraph_flags benchmark::benchmark)
target_compile_definitions(bench_pipeline PRIVATE POSEGRAPH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
