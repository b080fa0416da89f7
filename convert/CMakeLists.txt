# FLASH file → dataset folder: vertices, the uniform mesh, the conversion's stages.
add_library(amrcast_convert
  conversion.cc
  uniform_mesh.cc
  vertex_field.cc
)
add_library(amrcast::convert ALIAS amrcast_convert)
target_include_directories(amrcast_convert PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(amrcast_convert PUBLIC amrcast::common amrcast::flash amrcast::dataset
  amrcast::dataset_vdb PRIVATE TBB::tbb ZLIB::ZLIB nlohmann_json::nlohmann_json amrcast::warnings)
