# Benchmarks (Google Benchmark); run them by hand, never as tests: build/bin/bench_*.
function(amrcast_bench name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE amrcast::flash amrcast::convert amrcast::synth benchmark::benchmark amrcast::warnings)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
endfunction()

amrcast_bench(bench_read read_bench.cc)
amrcast_bench(bench_convert convert_bench.cc)
amrcast_bench(bench_render render_bench.cc)
target_link_libraries(bench_render PRIVATE amrcast::render)

# Not a Google Benchmark: the scaling model's machine file (mpiexec -np 2 machine_probe OUT).
add_executable(machine_probe machine_probe.cc)
target_link_libraries(machine_probe PRIVATE amrcast::render amrcast::render_mpi
  nlohmann_json::nlohmann_json amrcast::warnings)
set_target_properties(machine_probe PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
