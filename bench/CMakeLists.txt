find_package(benchmark REQUIRED)
file(GLOB SPINROLL_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${SPINROLL_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE spinroll::spinroll benchmark::benchmark spinroll_warnings)
  # Benchmarks read their inputs (scenarios/) from the source tree.
  target_compile_definitions(${name} PRIVATE SPINROLL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
