add_executable(posegraph main.cpp)
target_link_libraries(posegraph PRIVATE posegraph_algo posegraph_flags CLI11::CLI11 ${OpenCV_LIBS})
install(TARGETS posegraph RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
