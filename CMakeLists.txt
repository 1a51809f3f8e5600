cmake_minimum_required(VERSION 3.22)
project(spinroll VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Roll angle of fast-rotating objects: gyro error-state Kalman filter with magnetometer, optical and accelerometer corrections")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(SPINROLL_BUILD_TESTS "Build the GoogleTest suite" ON)
option(SPINROLL_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(SPINROLL_WERROR "Treat warnings as errors on spinroll's own targets" ON)
option(SPINROLL_BUILD_PYTHON "Build the Python package (pybind11)" ON)
option(SPINROLL_BUILD_FUZZ "Build the libFuzzer targets (clang; the fuzz preset)" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# The cross build for a Cortex-M4F (cmake --preset cortex-m4, cmake/arm-none-eabi.cmake):
# the firmware alone (firmware/CMakeLists.txt).
if(CMAKE_CROSSCOMPILING)
  add_subdirectory(firmware)
  return()
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(FastFloat REQUIRED)
list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
find_package(GeographicLib REQUIRED)  # cmake/FindGeographicLib.cmake: GeographicLib::GeographicLib

# Warnings for spinroll's own targets only.
add_library(spinroll_warnings INTERFACE)
target_compile_options(spinroll_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion -Wnon-virtual-dtor
  -Wold-style-cast -Wcast-align -Wnull-dereference -Wdouble-promotion -Wformat=2
  # GCC 12 reports std::string concatenation falsely (GCC bug 105329).
  $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>
  $<$<BOOL:${SPINROLL_WERROR}>:-Werror>)

add_subdirectory(src)
add_subdirectory(apps/spinroll)
add_subdirectory(firmware)

if(SPINROLL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SPINROLL_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(SPINROLL_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(SPINROLL_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()

# Installation: the command, the headers and a CMake package (find_package(spinroll)).
install(DIRECTORY include/spinroll DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT spinrollTargets NAMESPACE spinroll:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/spinroll)
configure_package_config_file(cmake/spinrollConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/spinrollConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/spinroll)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/spinrollConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/spinrollConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/spinrollConfigVersion.cmake
              cmake/FindGeographicLib.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/spinroll)
install(DIRECTORY data/ DESTINATION ${CMAKE_INSTALL_DATADIR}/spinroll)
install(DIRECTORY scenarios/ DESTINATION ${CMAKE_INSTALL_DATADIR}/spinroll/scenarios)
