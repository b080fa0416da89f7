add_library(amrcast_render
  camera.cc
  comm/agree.cc
  comm/in_process.cc
  compositing/binary_swap.cc
  compositing/compositing.cc
  compositing/direct_send.cc
  compositing/radix_k.cc
  compositing/schedule.cc
  partition.cc
  q8_kernel.cc
  raycaster.cc
  parallel_render.cc
  segment_exchange.cc
  transfer_function.cc
  volume.cc
)
add_library(amrcast::render ALIAS amrcast_render)
target_include_directories(amrcast_render PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(amrcast_render PUBLIC amrcast::common amrcast::dataset PRIVATE TBB::tbb amrcast::warnings)

# MPI stays in one small library behind the Communicator interface.
add_library(amrcast_render_mpi comm/mpi_communicator.cc)
add_library(amrcast::render_mpi ALIAS amrcast_render_mpi)
target_link_libraries(amrcast_render_mpi PUBLIC amrcast::render PRIVATE MPI::MPI_CXX amrcast::warnings)
