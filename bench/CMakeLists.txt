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

# soak_posegraphd [FRAMES]: the real daemon replaying frames as fast as it goes with 16 Modbus
# pollers and one reconnecting client; RSS, descriptors and threads sampled (issue 10).
add_executable(soak_posegraphd soak_posegraphd.cpp)
target_link_libraries(soak_posegraphd PRIVATE posegraph_flags PkgConfig::MODBUS)
target_compile_definitions(soak_posegraphd PRIVATE POSEGRAPH_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  POSEGRAPHD_PATH="$<TARGET_FILE:posegraphd>" POSEGRAPH_DEFAULT_GRAPH="${PROJECT_BINARY_DIR}/systemd/default.pgraph")
