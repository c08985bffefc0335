# The unit is a template: paths come from GNUInstallDirs.
set(POSEGRAPH_UNIT_DIR "${CMAKE_INSTALL_PREFIX}/lib/systemd/system" CACHE PATH "Where posegraphd.service is installed")
configure_file(posegraphd.service.in ${CMAKE_CURRENT_BINARY_DIR}/posegraphd.service @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/posegraphd.service DESTINATION ${POSEGRAPH_UNIT_DIR})

# The default graph, built here from the project's generated motions, or from a BVH folder
# given at configure time (-DPOSEGRAPH_DEFAULT_GRAPH_BVH=/path/to/bvh). Never committed.
# A cross build runs a native posegraph for this (POSEGRAPH_HOST_CLI, see the top-level
# CMakeLists.txt): graph files are the same on every architecture.
if(CMAKE_CROSSCOMPILING)
  if(NOT TARGET posegraph_host)
    message(FATAL_ERROR "a cross build needs a native posegraph to build the default graph: "
      "configure with -DPOSEGRAPH_HOST_CLI=/path/to/native/posegraph "
      "(scripts/cross-build.sh and scripts/package.sh do that)")
  endif()
  set(_graph_tool posegraph_host)
else()
  set(_graph_tool posegraph)
endif()
set(POSEGRAPH_DEFAULT_GRAPH_BVH "" CACHE PATH "BVH folder to build the installed default graph from (empty: generated motions)")
if(POSEGRAPH_DEFAULT_GRAPH_BVH)
  set(_graph_source --bvh ${POSEGRAPH_DEFAULT_GRAPH_BVH})
else()
  set(_graph_source --generated --node-threshold 0.25 --edge-threshold 0.6)
endif()
add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/default.pgraph
  COMMAND ${_graph_tool} build ${_graph_source} --camera ${PROJECT_SOURCE_DIR}/config/camera.toml
          --out ${CMAKE_CURRENT_BINARY_DIR}/default.pgraph
  DEPENDS ${_graph_tool} ${PROJECT_SOURCE_DIR}/config/camera.toml
  COMMENT "Building the default posture graph")
add_custom_target(default_graph ALL DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/default.pgraph)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/default.pgraph DESTINATION ${CMAKE_INSTALL_DATADIR}/posegraph)

# The box configuration, pointing at the installed default graph.
set(POSEGRAPH_GRAPH_PATH "${CMAKE_INSTALL_FULL_DATADIR}/posegraph/default.pgraph")
configure_file(${PROJECT_SOURCE_DIR}/config/posegraphd.toml ${CMAKE_CURRENT_BINARY_DIR}/posegraphd.toml @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/posegraphd.toml DESTINATION ${CMAKE_INSTALL_FULL_SYSCONFDIR}/posegraph)
install(FILES ${PROJECT_SOURCE_DIR}/config/camera.toml DESTINATION ${CMAKE_INSTALL_FULL_SYSCONFDIR}/posegraph)
install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/posegraphd.sysusers RENAME posegraph.conf DESTINATION ${CMAKE_INSTALL_PREFIX}/lib/sysusers.d)
