# The dataset folder: its names, manifest.json, the quantizer and the .q8 cache.
add_library(amrcast_dataset
  float_grids.cc
  manifest.cc
  q8_cache.cc
)
add_library(amrcast::dataset ALIAS amrcast_dataset)
target_include_directories(amrcast_dataset PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(amrcast_dataset PUBLIC amrcast::common
  PRIVATE ZLIB::ZLIB nlohmann_json::nlohmann_json ${CMAKE_DL_LIBS} amrcast::warnings)

# levels.vdb and the uniform .vdb: the only library that links OpenVDB. Always shared, beside
# amrcast_dataset, so that a renderer can load it on demand (float_grids.h).
add_library(amrcast_dataset_vdb SHARED levels_vdb.cc)
add_library(amrcast::dataset_vdb ALIAS amrcast_dataset_vdb)
target_link_libraries(amrcast_dataset_vdb PUBLIC amrcast::dataset
  PRIVATE OpenVDB::openvdb TBB::tbb amrcast::warnings)
