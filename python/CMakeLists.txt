# The Python package `spinroll`: the extension _spinroll (pybind11) and the Python layer,
# assembled in build/python/spinroll/ so that `PYTHONPATH=build/python python3 -c "import
# spinroll"` works after the build, and installed into SPINROLL_PYTHON_INSTALL_DIR.
# Debian's interpreter, numpy and pybind11 (scripts/setup installs them); another python3
# first on the PATH is not taken: SPINROLL_PYTHON names the interpreter.
set(SPINROLL_PYTHON /usr/bin/python3 CACHE FILEPATH "The Python interpreter the package is built for")
set(Python_EXECUTABLE ${SPINROLL_PYTHON})
set(PYBIND11_FINDPYTHON ON)
find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.6 CONFIG REQUIRED)

set(SPINROLL_PYTHON_DIR ${PROJECT_BINARY_DIR}/python/spinroll)
pybind11_add_module(spinroll_python MODULE NO_EXTRAS src/module.cpp)
set_target_properties(spinroll_python PROPERTIES OUTPUT_NAME _spinroll
                                                 LIBRARY_OUTPUT_DIRECTORY ${SPINROLL_PYTHON_DIR})
target_link_libraries(spinroll_python PRIVATE spinroll::spinroll spinroll_warnings)
target_compile_definitions(spinroll_python PRIVATE SPINROLL_VERSION="${PROJECT_VERSION}")

# The Python sources, copied beside the extension whenever they change.
set(SPINROLL_PY_SOURCES __init__.py errors.py)
set(_copied)
foreach(f ${SPINROLL_PY_SOURCES})
  add_custom_command(OUTPUT ${SPINROLL_PYTHON_DIR}/${f}
                     COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/spinroll/${f} ${SPINROLL_PYTHON_DIR}/${f}
                     DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/spinroll/${f})
  list(APPEND _copied ${SPINROLL_PYTHON_DIR}/${f})
endforeach()
# Where a package used from the build tree finds the WMM coefficients.
file(GENERATE OUTPUT ${SPINROLL_PYTHON_DIR}/_build.py
     CONTENT "SOURCE_DATA_DIR = \"${PROJECT_SOURCE_DIR}/data\"\n")
add_custom_target(spinroll_python_sources ALL DEPENDS ${_copied})
add_dependencies(spinroll_python spinroll_python_sources)

set(SPINROLL_PYTHON_INSTALL_DIR
    "${CMAKE_INSTALL_LIBDIR}/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages"
    CACHE STRING "Where the Python package is installed (relative to the prefix)")
install(TARGETS spinroll_python LIBRARY DESTINATION ${SPINROLL_PYTHON_INSTALL_DIR}/spinroll)
foreach(f ${SPINROLL_PY_SOURCES})
  install(FILES spinroll/${f} DESTINATION ${SPINROLL_PYTHON_INSTALL_DIR}/spinroll)
endforeach()

if(SPINROLL_BUILD_TESTS)
  add_test(NAME python
           COMMAND ${SPINROLL_PYTHON} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python PROPERTIES
    TIMEOUT 600
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;SPINROLL_BINARY=$<TARGET_FILE:spinroll_cli>;SPINROLL_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endif()
