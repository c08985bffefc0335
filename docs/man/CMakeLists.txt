# posegraph(1) and posegraphd(8): hand-written roff with the version and installed paths filled
# in, gzipped (Debian policy) when gzip is there. ctest -R man_pages checks them against --help.
set(VERSION ${PROJECT_VERSION})
set(SYSCONFDIR ${CMAKE_INSTALL_FULL_SYSCONFDIR})
set(DATADIR ${CMAKE_INSTALL_FULL_DATADIR})
set(UNITDIR ${POSEGRAPH_UNIT_DIR})
find_program(POSEGRAPH_GZIP gzip)
set(_pages)
foreach(page posegraph.1 posegraphd.8)
  configure_file(${page}.in ${page} @ONLY)
  string(REGEX REPLACE "^.*\\." "" section ${page})
  if(POSEGRAPH_GZIP)
    add_custom_command(OUTPUT ${page}.gz
      COMMAND ${POSEGRAPH_GZIP} -9nc ${page} > ${page}.gz
      DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/${page}
      WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    list(APPEND _pages ${CMAKE_CURRENT_BINARY_DIR}/${page}.gz)
    install(FILES ${CMAKE_CURRENT_BINARY_DIR}/${page}.gz DESTINATION ${CMAKE_INSTALL_MANDIR}/man${section})
  else()
    install(FILES ${CMAKE_CURRENT_BINARY_DIR}/${page} DESTINATION ${CMAKE_INSTALL_MANDIR}/man${section})
  endif()
endforeach()
if(_pages)
  add_custom_target(man_pages ALL DEPENDS ${_pages})
endif()
