# The colour-map tables (data in colormaps/*.txt) as one generated source.
file(GLOB colormap_tables CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/colormaps/*.txt)
set(colormap_source ${CMAKE_CURRENT_BINARY_DIR}/colormap_tables.cc)
add_custom_command(OUTPUT ${colormap_source}
  COMMAND ${CMAKE_COMMAND} -DDIR=${CMAKE_CURRENT_SOURCE_DIR}/colormaps -DOUT=${colormap_source}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/colormaps/embed.cmake
  DEPENDS ${colormap_tables} ${CMAKE_CURRENT_SOURCE_DIR}/colormaps/embed.cmake
  COMMENT "Embedding the colour maps")

# The Communicator interface (render/comm/communicator.h) and its in-process implementation:
# what the parallel renderer and the series converter talk through.
amrcast_library(comm
  SOURCES comm/agree.cc comm/in_process.cc
  PUBLIC amrcast::common)

# The renderer: job, camera, transfer function, loading, casting, compositing, timings.json.
amrcast_library(render
  SOURCES ${colormap_source} camera.cc colorbar.cc colormap.cc compositing/binary_swap.cc preintegration.cc
          compositing/compositing.cc compositing/direct_send.cc compositing/radix_k.cc
          compositing/schedule.cc parallel_render.cc partition.cc plotfile.cc occupancy.cc q8_kernel.cc raycaster.cc
          render_job.cc run_record.cc segment_exchange.cc slice.cc target.cc transfer_function.cc visibility_order.cc volume.cc
  PUBLIC amrcast::dataset amrcast::comm
  PRIVATE TBB::tbb Freetype::Freetype)

# MPI stays in one small library behind the Communicator interface.
amrcast_library(render_mpi
  SOURCES comm/mpi_communicator.cc
  PUBLIC amrcast::comm
  PRIVATE MPI::MPI_CXX)
# The caster and its kernel at -O3: 5% off the oblique bow-shock view (an orbit of 20 views, one
# thread, 0.94 s at -O2 against 0.89 s), the same image.
set_source_files_properties(q8_kernel.cc PROPERTIES COMPILE_OPTIONS -O3)
set_source_files_properties(raycaster.cc PROPERTIES COMPILE_OPTIONS -O3)
# The visible-cell scan reads every vertex of every loaded block; -O3 vectorizes its row loops.
set_source_files_properties(occupancy.cc PROPERTIES COMPILE_OPTIONS -O3)
