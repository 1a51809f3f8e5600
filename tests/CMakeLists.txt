find_package(GTest REQUIRED)
include(GoogleTest)

file(GLOB SPINROLL_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(spinroll_tests ${SPINROLL_TEST_SOURCES})
target_link_libraries(spinroll_tests PRIVATE spinroll::spinroll GTest::gtest_main spinroll_warnings)
target_include_directories(spinroll_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(spinroll_tests PRIVATE
  SPINROLL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SPINROLL_BINARY="$<TARGET_FILE:spinroll_cli>")
add_dependencies(spinroll_tests spinroll_cli)
gtest_discover_tests(spinroll_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
