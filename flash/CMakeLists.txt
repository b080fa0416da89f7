# FLASH/PARAMESH HDF5 files and their block table: the only library that links HDF5.
add_library(amrcast_flash
  block_table.cc
  flash_reader.cc
  flash_writer.cc
  h5.cc
)
add_library(amrcast::flash ALIAS amrcast_flash)
target_include_directories(amrcast_flash PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(amrcast_flash PRIVATE ${HDF5_INCLUDE_DIRS})
target_compile_definitions(amrcast_flash PRIVATE ${HDF5_DEFINITIONS})
target_link_libraries(amrcast_flash PUBLIC amrcast::common PRIVATE ${HDF5_C_LIBRARIES} amrcast::warnings)
