# `cpack -G DEB` (run in a build configured with -DCMAKE_INSTALL_PREFIX=/usr) makes
# posegraph_<version>_<arch>.deb: daemon, CLI, unit, sysusers file, default graph, and the
# configuration under /etc/posegraph as conffiles (an upgrade never overwrites local edits).
# Depends are generated from the shared libraries by dpkg-shlibdeps.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(aarch64|arm64)$")
  set(_deb_arch arm64)
elseif(CMAKE_SYSTEM_PROCESSOR MATCHES "^arm")
  set(_deb_arch armhf)
elseif(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  set(_deb_arch amd64)
else()
  set(_deb_arch ${CMAKE_SYSTEM_PROCESSOR})
endif()

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME posegraph)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "posegraph maintainers <posegraph@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "markerless motion capture to Modbus/TCP (posture graph)")
set(CPACK_PACKAGE_DESCRIPTION
    "posegraphd watches one person in front of a green screen with one camera, matches their\n\
silhouette against a posture graph built from motion capture, and publishes joint angles over\n\
Modbus/TCP with status on GPIO lines. posegraph is the offline command line.")
set(CPACK_PACKAGING_INSTALL_PREFIX ${CMAKE_INSTALL_PREFIX})
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE ${_deb_arch})
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_STRIP_FILES ON)
# Cross builds: dpkg-shlibdeps must look at the target's multiarch libraries.
if(CMAKE_CROSSCOMPILING AND CMAKE_LIBRARY_ARCHITECTURE)
  set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS_PRIVATE_DIRS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}
                                                  /lib/${CMAKE_LIBRARY_ARCHITECTURE})
endif()
set(CPACK_DEBIAN_PACKAGE_DEPENDS "adduser")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "systemd")

set(_deb_dir ${CMAKE_BINARY_DIR}/deb-control)
file(MAKE_DIRECTORY ${_deb_dir})
file(WRITE ${_deb_dir}/conffiles
     "${CMAKE_INSTALL_FULL_SYSCONFDIR}/posegraph/posegraphd.toml\n"
     "${CMAKE_INSTALL_FULL_SYSCONFDIR}/posegraph/camera.toml\n")
configure_file(${PROJECT_SOURCE_DIR}/cmake/deb/postinst ${_deb_dir}/postinst @ONLY
               FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
configure_file(${PROJECT_SOURCE_DIR}/cmake/deb/prerm ${_deb_dir}/prerm @ONLY
               FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
configure_file(${PROJECT_SOURCE_DIR}/cmake/deb/postrm ${_deb_dir}/postrm @ONLY
               FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA ${_deb_dir}/conffiles ${_deb_dir}/postinst ${_deb_dir}/prerm ${_deb_dir}/postrm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
include(CPack)
