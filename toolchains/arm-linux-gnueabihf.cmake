# Cross build for arm-linux-gnueabihf with Debian's cross compiler (g++-arm-linux-gnueabihf).
# ctest runs the target's test binaries on the build machine through
# qemu-user, with the cross sysroot's libraries (qemu-arm-static -L).
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR arm)
set(VELEST_CROSS_TRIPLE arm-linux-gnueabihf)
set(VELEST_CROSS_SYSROOT /usr/${VELEST_CROSS_TRIPLE})

set(CMAKE_C_COMPILER ${VELEST_CROSS_TRIPLE}-gcc)
set(CMAKE_CXX_COMPILER ${VELEST_CROSS_TRIPLE}-g++)
# Cortex-A class ARMv7 with VFPv4 and NEON (Debian's armhf default is vfpv3-d16).
set(CMAKE_C_FLAGS_INIT "-mfpu=neon-vfpv4 -mfloat-abi=hard")
set(CMAKE_CXX_FLAGS_INIT "-mfpu=neon-vfpv4 -mfloat-abi=hard")

set(CMAKE_CROSSCOMPILING_EMULATOR qemu-arm-static;-L;${VELEST_CROSS_SYSROOT})

# Target libraries come from the cross sysroot; header-only host packages
# (Eigen, toml++) and host programs (python3) from the build machine.
set(CMAKE_FIND_ROOT_PATH ${VELEST_CROSS_SYSROOT})
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)
