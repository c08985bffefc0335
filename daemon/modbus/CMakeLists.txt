# posegraph_modbus: the Modbus/TCP server (server.h), its framing and request checks
# (framing.h), its listening socket (listen.h), the client allow list (allow_list.h), the register map (registers.h) and the
# defaults and ranges the configuration shares (limits.h).

# GLOBAL: the tests (another directory) link PkgConfig::MODBUS for their libmodbus clients.
pkg_check_modules(MODBUS REQUIRED IMPORTED_TARGET GLOBAL libmodbus)

add_library(posegraph_modbus STATIC
  allow_list.cpp
  connection.cpp
  framing.cpp
  listen.cpp
  registers.cpp
  server.cpp)
target_include_directories(posegraph_modbus PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(posegraph_modbus PUBLIC posegraph_log PRIVATE posegraph_flags PkgConfig::MODBUS)
