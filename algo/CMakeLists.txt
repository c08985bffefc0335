# The method, no hardware: one small library per concept, each depending only on the ones
# before it (docs/architecture.md):
#   core -> mocap -> vision -> graph -> match -> track        (the per-frame path: posegraphd)
#   offline (renderer, clip rendering, graph builder, evaluation) -> all of the above
# Headers are included by their path from the repository root: "algo/track/tracker.h".
add_subdirectory(core)
add_subdirectory(mocap)
add_subdirectory(vision)
add_subdirectory(graph)
add_subdirectory(match)
add_subdirectory(track)
add_subdirectory(offline)

# Everything, for the CLI, the tests and the benchmarks (posegraphd links posegraph_track).
add_library(posegraph_algo INTERFACE)
target_link_libraries(posegraph_algo INTERFACE posegraph_offline)
