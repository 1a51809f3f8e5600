# libFuzzer targets (clang only: the "fuzz" preset, `make fuzz`). Each links the shared
# target code with one entry point; the corpora in corpus/NAME are their seeds.
foreach(name csv_reader estimator estimator_config scenario import_map)
  add_executable(fuzz_${name} fuzz_main.cpp targets.cpp)
  target_compile_definitions(fuzz_${name} PRIVATE SPINROLL_FUZZ_TARGET=${name}
                                                  SPINROLL_FUZZ_NAME="${name}")
  target_link_libraries(fuzz_${name} PRIVATE spinroll::spinroll)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
endforeach()
