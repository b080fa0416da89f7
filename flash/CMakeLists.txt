# FLASH/PARAMESH HDF5 files and their block table: the only library that links HDF5.
amrcast_library(flash
  SOURCES block_table.cc flash_reader.cc flash_writer.cc h5.cc
  PUBLIC amrcast::common
  PRIVATE ${HDF5_C_LIBRARIES})
target_include_directories(amrcast_flash PRIVATE ${HDF5_INCLUDE_DIRS})
target_compile_definitions(amrcast_flash PRIVATE ${HDF5_DEFINITIONS})
