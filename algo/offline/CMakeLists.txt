# posegraph_offline: what only the workstation runs: the body renderer and rendered clips, the
# graph builder and accuracy evaluation. posegraphd does not link it.
posegraph_add_library(posegraph_offline
  render.cpp
  clip_renderer.cpp
  scene.cpp
  build.cpp
  evaluate.cpp
  DEPS posegraph_track posegraph_mocap posegraph_vision Threads::Threads)
