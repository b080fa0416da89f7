add_library(amrcast_cli_util STATIC cli_util.cc)
target_link_libraries(amrcast_cli_util PUBLIC amrcast::common PRIVATE amrcast::warnings)

add_executable(amrcast-info info_main.cc)
target_link_libraries(amrcast-info PRIVATE amrcast_cli_util amrcast::flash amrcast::dataset amrcast::convert CLI11::CLI11
  nlohmann_json::nlohmann_json amrcast::warnings)
set_target_properties(amrcast-info PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

add_executable(amrcast-convert convert_main.cc)
target_link_libraries(amrcast-convert PRIVATE amrcast_cli_util amrcast::convert amrcast::render_mpi CLI11::CLI11 TBB::tbb amrcast::warnings)

add_executable(amrcast-report report_main.cc)
target_link_libraries(amrcast-report PRIVATE amrcast_cli_util amrcast::report CLI11::CLI11 nlohmann_json::nlohmann_json amrcast::warnings)
add_dependencies(amrcast-report amrcast-render)

set_target_properties(amrcast-convert amrcast-report PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

add_executable(amrcast-render render_main.cc)
target_link_libraries(amrcast-render PRIVATE amrcast_cli_util amrcast::render amrcast::render_mpi CLI11::CLI11 nlohmann_json::nlohmann_json amrcast::warnings)
set_target_properties(amrcast-render PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
add_dependencies(amrcast-render amrcast_plotfile)  # opened on demand for FLASH files

add_executable(amrcast-synth synth_main.cc)
target_link_libraries(amrcast-synth PRIVATE amrcast_cli_util amrcast::synth amrcast::flash CLI11::CLI11 amrcast::warnings)
set_target_properties(amrcast-synth PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
