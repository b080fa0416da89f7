add_library(amrcast_synth datasets.cc tree_builder.cc)
add_library(amrcast::synth ALIAS amrcast_synth)
target_link_libraries(amrcast_synth PUBLIC amrcast::common PRIVATE amrcast::warnings)

add_executable(amrcast-synth synth_main.cc)
target_link_libraries(amrcast-synth PRIVATE amrcast_cli_util amrcast::synth amrcast::convert CLI11::CLI11 amrcast::warnings)
set_target_properties(amrcast-synth PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
