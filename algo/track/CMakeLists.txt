# posegraph_track: path selection over a window of frames, the tracker, and the per-frame
# pipeline (frame -> silhouette -> canonical image -> tracker). All posegraphd needs of algo/.
posegraph_add_library(posegraph_track
  path.cpp
  tracker.cpp
  appearance.cpp
  frame_pipeline.cpp
  DEPS posegraph_match posegraph_vision)
