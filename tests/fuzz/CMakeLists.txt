# Fuzz targets: their bodies are a library that the regression test runs over the corpus in
# every build; with AMRCAST_FUZZ=ON (clang, scripts/fuzz.sh) each also becomes a libFuzzer binary.
add_library(amrcast_fuzz_targets STATIC fuzz_targets.cc flash_reader_target.cc)
target_link_libraries(amrcast_fuzz_targets PUBLIC amrcast::render amrcast::convert amrcast::flash
  amrcast::synth amrcast::common PRIVATE ${HDF5_C_LIBRARIES} amrcast::warnings)
target_include_directories(amrcast_fuzz_targets PRIVATE ${HDF5_INCLUDE_DIRS})

amrcast_test(fuzz_regression_tests regression_test.cc)
target_link_libraries(fuzz_regression_tests PRIVATE amrcast_fuzz_targets)
target_compile_definitions(fuzz_regression_tests PRIVATE AMRCAST_FUZZ_CORPUS="${CMAKE_CURRENT_SOURCE_DIR}/corpus")

if(AMRCAST_FUZZ)
  foreach(target q8 f32 manifest transfer_function camera block_table flash_reader)
    add_executable(fuzz_${target} fuzz_${target}.cc)
    target_link_libraries(fuzz_${target} PRIVATE amrcast_fuzz_targets)
    target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
    set_target_properties(fuzz_${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
  endforeach()
endif()
