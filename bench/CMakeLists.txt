add_executable(bench_pipeline bench_pipeline.cpp)
target_link_libraries(bench_pipeline PRIVATE posegraph_algo posegraph_flags benchmark::benchmark)
target_compile_definitions(bench_pipeline PRIVATE POSEGRAPH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(bench_daemon bench_daemon.cpp)
target_link_libraries(bench_daemon PRIVATE posegraph_daemon_mock posegraph_algo posegraph_flags PkgConfig::MODBUS)
target_compile_definitions(bench_daemon PRIVATE POSEGRAPH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The per-frame pipeline once over raw frames, no benchmark framework: for instruction counts
# (callgrind, QEMU) and timing, native and cross (see docs/arm-performance.md).
add_executable(bench_frames bench_frames.cpp)
target_link_libraries(bench_frames PRIVATE posegraph_algo posegraph_flags)
target_compile_definitions(bench_frames PRIVATE POSEGRAPH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
