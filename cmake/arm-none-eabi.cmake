# Cross build for a Cortex-M4F with Debian's gcc-arm-none-eabi and libnewlib-arm-none-eabi
# (scripts/setup installs them): cmake --preset cortex-m4 (build-m4/).
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)

set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_CXX_COMPILER arm-none-eabi-g++)
# No start-up files or system calls for the compiler checks: they build a static library.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

set(SPINROLL_M4_FLAGS "-mcpu=cortex-m4 -mfpu=fpv4-sp-d16 -mfloat-abi=hard -mthumb")
set(CMAKE_C_FLAGS_INIT "${SPINROLL_M4_FLAGS}")
set(CMAKE_CXX_FLAGS_INIT "${SPINROLL_M4_FLAGS}")
set(CMAKE_EXE_LINKER_FLAGS_INIT "${SPINROLL_M4_FLAGS}")

set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
