# The posegraph CLI. Without OpenCV (a cross build) it keeps build, info, export-nodes and
# eval; render, track and demo need image and video files and say so.
add_executable(posegraph main.cpp)
target_link_libraries(posegraph PRIVATE posegraph_algo posegraph_flags CLI11::CLI11)
if(POSEGRAPH_HAVE_OPENCV)
  target_link_libraries(posegraph PRIVATE ${OpenCV_LIBS})
  target_compile_definitions(posegraph PRIVATE POSEGRAPH_HAVE_OPENCV=1)
else()
  target_compile_definitions(posegraph PRIVATE POSEGRAPH_HAVE_OPENCV=0)
endif()
install(TARGETS posegraph RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
