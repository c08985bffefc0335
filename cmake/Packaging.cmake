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

# The Raspberry Pi OS flavour (scripts/package.sh arm64-rpi): built against the Raspberry Pi fork
# of libcamera (0.7.x), which is no Debian package on the build machine, so dpkg-shlibdeps finds
# the library (in the link prefix) but no package for it: the Depends on Raspberry Pi OS's package
# is written here (Debian's naming, libcamera0.MINOR for soname libcamera.so.0.MINOR). A package
# of its own, posegraph-rpi, that replaces posegraph: apt never moves a box between the flavours.
set(POSEGRAPH_DEB_FLAVOUR "" CACHE STRING "Package flavour: empty (Debian 12) or rpi (Raspberry Pi OS's libcamera)")
if(POSEGRAPH_DEB_FLAVOUR STREQUAL "rpi")
  if(NOT LIBCAMERA_VERSION MATCHES "^0\\.([1-9][0-9]*)\\.([0-9]+)")
    message(FATAL_ERROR "POSEGRAPH_DEB_FLAVOUR=rpi needs libcamera 0.1 or later from pkg-config, found '${LIBCAMERA_VERSION}'")
  endif()
  set(CPACK_PACKAGE_NAME posegraph-rpi)
  string(APPEND CPACK_DEBIAN_PACKAGE_DEPENDS ", libcamera0.${CMAKE_MATCH_1} (>= 0.${CMAKE_MATCH_1}.${CMAKE_MATCH_2})")
  # The Raspberry Pi cameras need the IPA modules (ipa_rpi_pisp.so, ipa_rpi_vc4.so).
  string(APPEND CPACK_DEBIAN_PACKAGE_RECOMMENDS ", libcamera-ipa")
  set(CPACK_DEBIAN_PACKAGE_CONFLICTS posegraph)
  set(CPACK_DEBIAN_PACKAGE_REPLACES posegraph)
  set(CPACK_DEBIAN_PACKAGE_PROVIDES "posegraph (= ${PROJECT_VERSION})")
  string(APPEND CPACK_PACKAGE_DESCRIPTION "\n\
This is the Raspberry Pi OS flavour, built against the Raspberry Pi fork of libcamera\n\
${LIBCAMERA_VERSION}; on Debian 12 install posegraph instead.")
  list(APPEND CPACK_DEBIAN_PACKAGE_SHLIBDEPS_PRIVATE_DIRS ${LIBCAMERA_LIBRARY_DIRS})
elseif(POSEGRAPH_DEB_FLAVOUR)
  message(FATAL_ERROR "POSEGRAPH_DEB_FLAVOUR: unknown flavour '${POSEGRAPH_DEB_FLAVOUR}' (empty or rpi)")
endif()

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
