file(GLOB SPINROLL_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(spinroll_cli ${SPINROLL_APP_SOURCES})
set_target_properties(spinroll_cli PROPERTIES OUTPUT_NAME spinroll
                                              RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_link_libraries(spinroll_cli PRIVATE spinroll::spinroll CLI11::CLI11 spinroll_warnings)
target_compile_definitions(spinroll_cli PRIVATE SPINROLL_VERSION="${PROJECT_VERSION}"
                                             SPINROLL_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
install(TARGETS spinroll_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# MPI for `spinroll campaign` under mpirun (Open MPI); without it the command still runs on
# one machine, on threads and in shards, and refuses a launch by mpirun.
option(SPINROLL_WITH_MPI "Build spinroll campaign with MPI when an MPI library is found" ON)
if(SPINROLL_WITH_MPI)
  # The C API through the C++ compiler, without the removed C++ bindings.
  set(MPI_CXX_SKIP_MPICXX ON)
  find_package(MPI COMPONENTS CXX)
  if(MPI_CXX_FOUND)
    target_link_libraries(spinroll_cli PRIVATE MPI::MPI_CXX)
    target_compile_definitions(spinroll_cli PRIVATE SPINROLL_HAVE_MPI)
    set(SPINROLL_HAVE_MPI ON PARENT_SCOPE)  # the tests run it under mpirun
  endif()
endif()
