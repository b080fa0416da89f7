add_library(amrcast_render
  camera.cc
  comm/in_process.cc
  compositing/compositing.cc
  compositing/direct_send.cc
  compositing/radix_k.cc
  partition.cc
  raycaster.cc
  transfer_function.cc
  volume.cc
)
add_library(amrcast::render ALIAS amrcast_render)
target_include_directories(amrcast_render PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(amrcast_render PUBLIC amrcast::common amrcast::convert PRIVATE TBB::tbb amrcast::warnings)
