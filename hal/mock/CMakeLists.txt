# posegraph_hal_mock: MockCamera, MockGpio and MockClock, for tests and benchmarks only.
add_library(posegraph_hal_mock STATIC mock_camera.cpp mock_gpio.cpp)
target_link_libraries(posegraph_hal_mock PUBLIC posegraph_hal PRIVATE posegraph_flags)
