add_library(amrcast_common
  block_table.cc
  hierarchy.cc
  image.cc
  manifest.cc
  progress.cc
)
add_library(amrcast::common ALIAS amrcast_common)
target_include_directories(amrcast_common PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(amrcast_common PRIVATE amrcast::warnings nlohmann_json::nlohmann_json OpenEXR::OpenEXR PNG::PNG PUBLIC amrcast::sanitizers)
