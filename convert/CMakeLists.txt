# FLASH file → dataset folder: vertices, the uniform mesh, the conversion's stages.
amrcast_library(convert
  SOURCES conversion.cc derived.cc series.cc streamed_pass.cc uniform_mesh.cc vertex_field.cc
  PUBLIC amrcast::flash amrcast::dataset amrcast::comm
  PRIVATE TBB::tbb ZLIB::ZLIB muparser::muparser)

# OpenVDB is loaded on demand (dataset/float_grids.h), from the library built beside dataset.
add_dependencies(amrcast_convert amrcast_dataset_vdb)

# `amrcast-render PLOTFILE`: the converter behind one entry point, in a shared library that the
# renderer opens on demand (render/plotfile.cc), so that only such renders load HDF5.
amrcast_library(plotfile SHARED
  SOURCES plotfile_dataset.cc
  PRIVATE amrcast::convert)
