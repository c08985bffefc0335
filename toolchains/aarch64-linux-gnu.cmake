# Cross-compiling for 64-bit ARM boards (Raspberry Pi 3/4/5 with a 64-bit OS, ...) with
# Debian's cross compiler and the arm64 multiarch -dev packages installed beside the native ones
# (scripts/install-cross-deps.sh). Only compilers, search roots and the emulator: every flag
# is in CMakeLists.txt. Usage (scripts/cross-build.sh does this):
#   cmake -S . -B build-aarch64 -G Ninja --toolchain toolchains/aarch64-linux-gnu.cmake
# CMake reads this file more than once (every try_compile): it only sets, never appends.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(POSEGRAPH_CROSS_TRIPLE aarch64-linux-gnu)

set(CMAKE_C_COMPILER ${POSEGRAPH_CROSS_TRIPLE}-gcc)
set(CMAKE_CXX_COMPILER ${POSEGRAPH_CROSS_TRIPLE}-g++)

# Libraries, headers and CMake packages come from the cross prefix (the toolchain's own libc
# and libstdc++) and from / (multiarch: /usr/lib/aarch64-linux-gnu, /usr/include/...); programs
# are the build machine's.
set(CMAKE_FIND_ROOT_PATH /usr/${POSEGRAPH_CROSS_TRIPLE} /)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)

# pkg-config: the target's .pc files only (never the native ones in the default path).
set(ENV{PKG_CONFIG_LIBDIR} /usr/lib/${POSEGRAPH_CROSS_TRIPLE}/pkgconfig:/usr/share/pkgconfig)
unset(ENV{PKG_CONFIG_SYSROOT_DIR})  # the target's libraries are under /, not a sysroot

# ctest and gtest_discover_tests run the target's programs under qemu-user (package
# qemu-user). `-L /` takes the dynamic loader and libraries from the multiarch tree;
# `-L /usr/aarch64-linux-gnu` (the cross prefix) hangs in pthread_create.
find_program(POSEGRAPH_QEMU_AARCH64 qemu-aarch64 NO_CMAKE_FIND_ROOT_PATH)
if(POSEGRAPH_QEMU_AARCH64)
  set(CMAKE_CROSSCOMPILING_EMULATOR ${POSEGRAPH_QEMU_AARCH64} -L /)
endif()
