# posegraph_daemon_mock: the daemon's test doubles (RecordingNotifier) and the HAL's, for tests
# and benchmarks only; posegraphd never links it.
add_library(posegraph_daemon_mock INTERFACE)
target_link_libraries(posegraph_daemon_mock INTERFACE posegraph_daemon posegraph_hal_mock)
