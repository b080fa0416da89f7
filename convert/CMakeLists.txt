# FLASH file → dataset folder: vertices, the uniform mesh, the conversion's stages.
amrcast_library(convert
  SOURCES conversion.cc uniform_mesh.cc vertex_field.cc
  PUBLIC amrcast::flash amrcast::dataset amrcast::dataset_vdb
  PRIVATE TBB::tbb ZLIB::ZLIB)
