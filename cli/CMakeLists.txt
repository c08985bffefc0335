# The posegraph CLI: one file per subcommand, wired together in main.cpp. Without OpenCV (a
# cross build) it keeps build, info, export-nodes and eval; render, track and demo need image
# and video files and say so.
add_executable(posegraph
  main.cpp
  common.cpp
  build.cpp
  info.cpp
  export_nodes.cpp
  render.cpp
  track.cpp
  eval.cpp
  demo.cpp)
target_link_libraries(posegraph PRIVATE posegraph_algo posegraph_frame_folder posegraph_flags CLI11::CLI11)
target_compile_definitions(posegraph PRIVATE POSEGRAPH_VERSION="${PROJECT_VERSION}")
if(POSEGRAPH_HAVE_OPENCV)
  target_link_libraries(posegraph PRIVATE ${OpenCV_LIBS})
  target_compile_definitions(posegraph PRIVATE POSEGRAPH_HAVE_OPENCV=1)
else()
  target_compile_definitions(posegraph PRIVATE POSEGRAPH_HAVE_OPENCV=0)
endif()
install(TARGETS posegraph RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
