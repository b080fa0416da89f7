# Geometry, the AMR hierarchy and its validation, images, errors, atomic files, JSON fields,
# progress, libraries opened on demand: no HDF5, no OpenVDB, no MPI.
amrcast_library(common
  SOURCES atomic_file.cc folder_handle.cc hierarchy.cc image.cc json_fields.cc large_buffer.cc
    plugin.cc progress.cc
  PUBLIC nlohmann_json::nlohmann_json
  PRIVATE OpenEXR::OpenEXR PNG::PNG ${CMAKE_DL_LIBS})
