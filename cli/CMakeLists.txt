add_library(amrcast_cli_util STATIC cli_util.cc)
target_link_libraries(amrcast_cli_util PUBLIC amrcast::common PRIVATE amrcast::warnings)

add_executable(amrcast-info info_main.cc)
target_link_libraries(amrcast-info PRIVATE amrcast_cli_util amrcast::convert CLI11::CLI11
  nlohmann_json::nlohmann_json amrcast::warnings)
set_target_properties(amrcast-info PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
