# Finds GeographicLib and provides the imported target GeographicLib::GeographicLib.
# GeographicLib's own package configuration is used when it is installed (upstream builds
# ship one); otherwise the header and library are searched in the usual places
# (CMAKE_PREFIX_PATH, the system's), so nothing here names a machine's paths. Installed
# with spinroll's CMake package, for find_package(spinroll) to find the dependency the same way.
find_package(GeographicLib CONFIG QUIET NO_MODULE)
if(TARGET GeographicLib::GeographicLib)
  set(GeographicLib_FOUND TRUE)
  return()
endif()

find_path(GeographicLib_INCLUDE_DIR NAMES GeographicLib/Config.h)
find_library(GeographicLib_LIBRARY NAMES GeographicLib)
include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(GeographicLib REQUIRED_VARS GeographicLib_LIBRARY GeographicLib_INCLUDE_DIR)
mark_as_advanced(GeographicLib_INCLUDE_DIR GeographicLib_LIBRARY)

if(GeographicLib_FOUND AND NOT TARGET GeographicLib::GeographicLib)
  add_library(GeographicLib::GeographicLib UNKNOWN IMPORTED)
  set_target_properties(GeographicLib::GeographicLib PROPERTIES
    IMPORTED_LOCATION "${GeographicLib_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${GeographicLib_INCLUDE_DIR}")
endif()
