# posegraph_vision: the installation's camera model (camera file), green-screen segmentation,
# distance images and canonical encoding. No motion capture, no graph.
posegraph_add_library(posegraph_vision
  camera_model.cpp
  segment.cpp
  plate.cpp
  encode.cpp
  colour.cpp
  setup_check.cpp
  DEPS posegraph_core
  PRIVATE_DEPS posegraph_toml)
# The key's per-pixel loops are written plainly for the vectoriser (as the matcher's).
set_source_files_properties(segment.cpp PROPERTIES COMPILE_OPTIONS "-O3")
