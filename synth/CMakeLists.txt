# Synthetic AMR hierarchies with known answers (the paper's bow shock, Sedov, slabs, random
# trees), for amrcast-synth, the tests and the benchmarks.
amrcast_library(synth SOURCES datasets.cc tree_builder.cc PUBLIC amrcast::common)
