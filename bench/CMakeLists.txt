add_executable(bench_pipeline bench_pipeline.cpp)
target_link_libraries(bench_pipeline PRIVATE posegraph_algo posegraph_flags benchmark::benchmark)
target_compile_definitions(bench_pipeline PRIVATE POSEGRAPH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(bench_daemon bench_daemon.cpp)
target_link_libraries(bench_daemon PRIVATE posegraph_daemon posegraph_flags PkgConfig::MODBUS)
target_compile_definitions(bench_daemon PRIVATE POSEGRAPH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
