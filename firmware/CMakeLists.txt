# The firmware: the estimator's real-time part (include/spinroll/estimation/realtime_*.hpp)
# behind the C API of include/spinroll_fw.h, float, no heap, no exceptions, no RTTI, no I/O.
#   host build:  spinroll_fw (the library) and spinroll_fw_host (pack / run / unpack a replay)
#   cross build (cmake --preset cortex-m4): spinroll-fw.elf, the replay program for QEMU's
#                mps2-an386 board
enable_language(C)

# No exceptions, no RTTI, no thread-safe statics (nothing needs them), one section per
# function and datum so that the link keeps only what is called.
set(SPINROLL_FW_FLAGS -fno-exceptions -fno-rtti -fno-threadsafe-statics -ffunction-sections -fdata-sections)

add_library(spinroll_fw STATIC src/spinroll_fw.cpp)
# The optical events and the accelerometers can be left out of a board's build (flash; see
# docs/firmware.md, Memory): their configuration is then ignored.
option(SPINROLL_FW_EVENTS "firmware: the optical events (one-per-revolution pulse fits)" ON)
option(SPINROLL_FW_ACCELEROMETERS "firmware: the accelerometers (gravity roll, centripetal rate)" ON)
target_compile_definitions(spinroll_fw PRIVATE SPINROLL_FW_EVENTS=$<BOOL:${SPINROLL_FW_EVENTS}>
                                               SPINROLL_FW_ACCELEROMETERS=$<BOOL:${SPINROLL_FW_ACCELEROMETERS}>)
target_include_directories(spinroll_fw PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                       PRIVATE ${PROJECT_SOURCE_DIR}/include)
target_compile_features(spinroll_fw PRIVATE cxx_std_20)
target_compile_options(spinroll_fw PRIVATE ${SPINROLL_FW_FLAGS})

# The replay loop (C: the API is used from C), the same on the target and on the host.
add_library(spinroll_fw_replay STATIC replay/replay.c)
target_include_directories(spinroll_fw_replay PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/replay)
target_link_libraries(spinroll_fw_replay PUBLIC spinroll_fw)
target_compile_options(spinroll_fw_replay PRIVATE -std=c11 -ffunction-sections -fdata-sections
                                                  -Wall -Wextra -Wpedantic -Werror)

if(CMAKE_CROSSCOMPILING)
  # Eigen is header-only: the host's headers serve the target.
  find_path(SPINROLL_EIGEN_INCLUDE_DIR Eigen/Core PATH_SUFFIXES eigen3 PATHS /usr/include NO_CMAKE_FIND_ROOT_PATH REQUIRED)
  target_include_directories(spinroll_fw SYSTEM PRIVATE ${SPINROLL_EIGEN_INCLUDE_DIR})
  # Fixed-size Eigen objects only (any heap use is an error at compile time), no I/O. (On
  # the host the library keeps Eigen's defaults: it shares its templates with the desktop
  # code it is linked with.)
  target_compile_definitions(spinroll_fw PRIVATE EIGEN_NO_MALLOC EIGEN_NO_IO)
  # Per-function stack use (.su files beside the objects) and the call graph (.ci files),
  # for scripts/firmware-test's worst-case stack.
  target_compile_options(spinroll_fw PRIVATE -fstack-usage -fcallgraph-info=su -fno-math-errno)
  target_compile_options(spinroll_fw PRIVATE -Wall -Wextra -Wdouble-promotion -Werror)

  add_executable(spinroll_fw_elf replay/replay_semihost.c)
  target_compile_options(spinroll_fw_elf PRIVATE -std=c11 -ffunction-sections -fdata-sections -fstack-usage
                                                 -fcallgraph-info=su -Wall -Wextra -Werror)
  target_compile_options(spinroll_fw_replay PRIVATE -fstack-usage -fcallgraph-info=su)
  target_link_libraries(spinroll_fw_elf PRIVATE spinroll_fw_replay spinroll_fw m)
  target_link_options(spinroll_fw_elf PRIVATE -nostartfiles -T${CMAKE_CURRENT_SOURCE_DIR}/replay/mps2-an386.ld
                      -Wl,--gc-sections -Wl,-Map=${CMAKE_CURRENT_BINARY_DIR}/spinroll-fw.map)
  set_target_properties(spinroll_fw_elf PROPERTIES OUTPUT_NAME spinroll-fw SUFFIX .elf
                        LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/replay/mps2-an386.ld)
else()
  target_link_libraries(spinroll_fw PRIVATE Eigen3::Eigen spinroll_warnings)
  # The host's float build of the same library, and the replay's pack / run / unpack.
  add_executable(spinroll_fw_host host/spinroll_fw_host.cpp)
  target_link_libraries(spinroll_fw_host PRIVATE spinroll_fw_replay spinroll_fw spinroll::spinroll spinroll_warnings)
endif()
