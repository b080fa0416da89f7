# The renderer: job, camera, transfer function, loading, casting, compositing, timings.json.
amrcast_library(render
  SOURCES camera.cc comm/agree.cc comm/in_process.cc compositing/binary_swap.cc
          compositing/compositing.cc compositing/direct_send.cc compositing/radix_k.cc
          compositing/schedule.cc parallel_render.cc partition.cc plotfile.cc q8_kernel.cc raycaster.cc
          render_job.cc run_record.cc segment_exchange.cc transfer_function.cc visibility_order.cc volume.cc
  PUBLIC amrcast::dataset
  PRIVATE TBB::tbb)

# MPI stays in one small library behind the Communicator interface.
amrcast_library(render_mpi
  SOURCES comm/mpi_communicator.cc
  PUBLIC amrcast::render
  PRIVATE MPI::MPI_CXX)
