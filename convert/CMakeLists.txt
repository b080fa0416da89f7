add_library(amrcast_convert
  dataset.cc
  flash_reader.cc
  flash_writer.cc
  h5.cc
  levels_vdb.cc
  q8_cache.cc
  uniform_mesh.cc
  vertex_field.cc
)
add_library(amrcast::convert ALIAS amrcast_convert)
target_include_directories(amrcast_convert PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(amrcast_convert PRIVATE ${HDF5_INCLUDE_DIRS})
target_compile_definitions(amrcast_convert PRIVATE ${HDF5_DEFINITIONS})
target_link_libraries(amrcast_convert PUBLIC amrcast::common PRIVATE ${HDF5_C_LIBRARIES} TBB::tbb ZLIB::ZLIB OpenVDB::openvdb nlohmann_json::nlohmann_json amrcast::warnings)
