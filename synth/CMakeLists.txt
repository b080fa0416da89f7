# Synthetic AMR hierarchies with known answers (the paper's bow shock, Sedov, slabs, random
# trees), for amrcast-synth, the tests and the benchmarks.
add_library(amrcast_synth datasets.cc tree_builder.cc)
add_library(amrcast::synth ALIAS amrcast_synth)
target_include_directories(amrcast_synth PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(amrcast_synth PUBLIC amrcast::common PRIVATE amrcast::warnings)
