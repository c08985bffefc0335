# posegraph_graph: the graph file (load, validate, save) and the per-node image statistics.
posegraph_add_library(posegraph_graph
  graph.cpp
  node_stats.cpp
  DEPS posegraph_mocap posegraph_vision)
