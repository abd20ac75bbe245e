# Cross build for aarch64-linux-gnu with Debian's cross compiler (g++-aarch64-linux-gnu).
# ctest runs the target's test binaries on the build machine through
# qemu-user, with the cross sysroot's libraries (qemu-aarch64-static -L).
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(VELEST_CROSS_TRIPLE aarch64-linux-gnu)
set(VELEST_CROSS_SYSROOT /usr/${VELEST_CROSS_TRIPLE})

set(CMAKE_C_COMPILER ${VELEST_CROSS_TRIPLE}-gcc)
set(CMAKE_CXX_COMPILER ${VELEST_CROSS_TRIPLE}-g++)

set(CMAKE_CROSSCOMPILING_EMULATOR qemu-aarch64-static;-L;${VELEST_CROSS_SYSROOT})

# Target libraries come from the cross sysroot; header-only host packages
# (Eigen, toml++) and host programs (python3) from the build machine.
set(CMAKE_FIND_ROOT_PATH ${VELEST_CROSS_SYSROOT})
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)
