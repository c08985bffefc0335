# posegraph_core: vectors, images and pixel formats, Result/Error, units. Header-only.
add_library(posegraph_core INTERFACE)
target_include_directories(posegraph_core INTERFACE ${PROJECT_SOURCE_DIR})
