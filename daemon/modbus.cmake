# posegraph_modbus: the Modbus/TCP server and the register map (daemon/registers.h,
# daemon/modbus_server.h). Included from daemon/CMakeLists.txt; safe to include more than once.
include_guard(GLOBAL)

# GLOBAL: the tests (another directory) link PkgConfig::MODBUS for their libmodbus clients.
pkg_check_modules(MODBUS REQUIRED IMPORTED_TARGET GLOBAL libmodbus)

add_library(posegraph_modbus STATIC
  ${CMAKE_CURRENT_LIST_DIR}/registers.cpp
  ${CMAKE_CURRENT_LIST_DIR}/modbus_request.cpp
  ${CMAKE_CURRENT_LIST_DIR}/modbus_server.cpp)
target_include_directories(posegraph_modbus PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(posegraph_modbus PRIVATE posegraph_flags PkgConfig::MODBUS)
