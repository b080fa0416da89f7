# Benchmarks (Google Benchmark); run them by hand, never as tests: build/bin/bench_*.
function(amrcast_bench name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE amrcast::convert amrcast::synth benchmark::benchmark amrcast::warnings)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
endfunction()

amrcast_bench(bench_read read_bench.cc)
amrcast_bench(bench_convert convert_bench.cc)
amrcast_bench(bench_render render_bench.cc)
target_link_libraries(bench_render PRIVATE amrcast::render)
