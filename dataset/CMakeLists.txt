# The dataset folder: its names, manifest.json, the quantizer and the .q8 cache.
# Blosc (Debian's libblosc-dev, which OpenVDB uses too) compresses .q8 bricks (--compress).
find_library(AMRCAST_BLOSC_LIBRARY blosc REQUIRED)
amrcast_library(dataset
  SOURCES bytes.cc f32_cache.cc float_grids.cc manifest.cc q8_cache.cc series.cc
  PUBLIC amrcast::common
  PRIVATE ZLIB::ZLIB ${AMRCAST_BLOSC_LIBRARY})

# levels.vdb and the uniform .vdb: the only library that links OpenVDB. Always shared, beside
# amrcast_dataset, so that a renderer can load it on demand (float_grids.h).
amrcast_library(dataset_vdb SHARED
  SOURCES levels_vdb.cc
  PUBLIC amrcast::dataset
  PRIVATE OpenVDB::openvdb TBB::tbb)
