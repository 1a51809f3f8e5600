find_package(GTest REQUIRED)
include(GoogleTest)

file(GLOB SPINROLL_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/import/test_*.cpp)
add_executable(spinroll_tests ${SPINROLL_TEST_SOURCES} ${PROJECT_SOURCE_DIR}/fuzz/targets.cpp)
target_link_libraries(spinroll_tests PRIVATE spinroll::spinroll spinroll_fw GTest::gtest_main spinroll_warnings)
target_include_directories(spinroll_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(spinroll_tests PRIVATE
  SPINROLL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SPINROLL_BINARY="$<TARGET_FILE:spinroll_cli>")
add_dependencies(spinroll_tests spinroll_cli)
if(SPINROLL_HAVE_MPI)
  target_compile_definitions(spinroll_tests PRIVATE SPINROLL_HAVE_MPI MPIRUN="${MPIEXEC_EXECUTABLE}")
endif()
gtest_discover_tests(spinroll_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# spinroll report in a real browser: headless Chromium through Selenium (scripts/setup
# installs chromium, chromium-driver and python3-selenium; the test fails without them).
add_test(NAME report_browser
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/browser/test_report.py
                 $<TARGET_FILE:spinroll_cli>)
set_tests_properties(report_browser PROPERTIES TIMEOUT 300)

# estimate --stream and `-` through pipes (pytest, Debian's python3-pytest).
add_test(NAME stream
         COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/stream)
set_tests_properties(stream PROPERTIES TIMEOUT 300 ENVIRONMENT
  "SPINROLL_BINARY=$<TARGET_FILE:spinroll_cli>;SPINROLL_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
