file(GLOB SPINROLL_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(spinroll_cli ${SPINROLL_APP_SOURCES})
set_target_properties(spinroll_cli PROPERTIES OUTPUT_NAME spinroll
                                              RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_link_libraries(spinroll_cli PRIVATE spinroll::spinroll CLI11::CLI11 spinroll_warnings)
target_compile_definitions(spinroll_cli PRIVATE SPINROLL_VERSION="${PROJECT_VERSION}"
                                             SPINROLL_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
install(TARGETS spinroll_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
