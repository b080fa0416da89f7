# Geometry, the AMR hierarchy and its validation, images, errors, progress: no HDF5, no
# OpenVDB, no MPI.
add_library(amrcast_common
  atomic_file.cc
  hierarchy.cc
  image.cc
  json_fields.cc
  progress.cc
)
add_library(amrcast::common ALIAS amrcast_common)
target_include_directories(amrcast_common PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(amrcast_common PRIVATE amrcast::warnings OpenEXR::OpenEXR PNG::PNG
  PUBLIC nlohmann_json::nlohmann_json amrcast::sanitizers)
