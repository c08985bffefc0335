# posegraph_core: vectors, images and pixel formats, Result/Error, units, and the bounded
# reader every loader uses (read_file.h).
posegraph_add_library(posegraph_core read_file.cpp)
# posegraph_toml: the one front door to toml++ (toml_input.h), for the camera file and the
# daemon configuration.
posegraph_add_library(posegraph_toml toml_input.cpp DEPS posegraph_core PkgConfig::TOMLPP)
