include(GoogleTest)

add_library(amrcast_test_util STATIC test_util.cc)
target_link_libraries(amrcast_test_util PUBLIC amrcast::common GTest::gtest TBB::tbb ${HDF5_C_LIBRARIES}
  PRIVATE amrcast::warnings)
target_include_directories(amrcast_test_util PUBLIC ${HDF5_INCLUDE_DIRS})
target_compile_definitions(amrcast_test_util PUBLIC
  AMRCAST_BIN_DIR="${PROJECT_BINARY_DIR}/bin"
  AMRCAST_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")

# One test program per library folder; each file inside mirrors a source file.
function(amrcast_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE amrcast_test_util amrcast::flash amrcast::dataset
    amrcast::dataset_vdb amrcast::convert amrcast::synth
    GTest::gtest_main nlohmann_json::nlohmann_json amrcast::warnings)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

amrcast_test(common_tests
  common/hierarchy_test.cc
  common/folder_handle_test.cc
  common/image_test.cc)
target_link_libraries(common_tests PRIVATE OpenEXR::OpenEXR PNG::PNG)
amrcast_test(flash_tests
  flash/flash_roundtrip_test.cc
  flash/flash_layout_test.cc
  flash/block_table_test.cc
  flash/uniform_grid_test.cc
  flash/real_files_test.cc)
add_dependencies(flash_tests amrcast-convert amrcast-render amrcast-info)
target_link_libraries(flash_tests PRIVATE amrcast::render)
amrcast_test(dataset_tests
  dataset/f32_cache_test.cc
  dataset/q8_cache_test.cc
  dataset/levels_vdb_test.cc
  dataset/manifest_test.cc)
amrcast_test(convert_tests
  convert/vertex_field_test.cc
  convert/uniform_mesh_test.cc
  convert/streamed_conversion_test.cc)
amrcast_test(cli_tests
  cli/info_test.cc
  cli/bad_input_test.cc
  cli/convert_test.cc
  cli/render_test.cc
  cli/first_hour_test.cc
  cli/slice_test.cc
  cli/map2d_test.cc
  cli/series_test.cc
  cli/interrupt_test.cc)
add_dependencies(cli_tests amrcast-convert amrcast-report amrcast-render)
add_dependencies(cli_tests amrcast-info amrcast-synth)
target_link_libraries(cli_tests PRIVATE amrcast::render ZLIB::ZLIB)
amrcast_test(render_tests
  render/render_test_util.cc
  render/camera_test.cc
  render/occupancy_test.cc
  render/raycaster_test.cc
  render/q8_kernel_test.cc
  render/preintegration_test.cc
  render/target_test.cc
  render/transfer_function_test.cc
  render/compositing_test.cc
  render/schedule_test.cc
  render/run_record_test.cc
  render/parallel_render_test.cc
  render/segment_exchange_test.cc
  render/visibility_order_test.cc)
target_link_libraries(render_tests PRIVATE amrcast::render)
amrcast_test(report_tests
  report/report_test_util.cc
  report/timings_test.cc
  report/scaling_model_test.cc
  report/reports_test.cc)
target_link_libraries(report_tests PRIVATE amrcast::report)
add_dependencies(report_tests amrcast-report)

# MPI: the real thing under mpiexec, on a dataset made once (a CTest fixture).
set(AMRCAST_MPI_DATA ${CMAKE_CURRENT_BINARY_DIR}/mpi-data)
add_test(NAME mpi_make_dataset COMMAND bash -c
  "rm -rf '${AMRCAST_MPI_DATA}' && mkdir -p '${AMRCAST_MPI_DATA}' && \
   '${PROJECT_BINARY_DIR}/bin/amrcast-synth' bowshock -q -o '${AMRCAST_MPI_DATA}/bow' && \
   '${PROJECT_BINARY_DIR}/bin/amrcast-convert' -q '${AMRCAST_MPI_DATA}/bow' -o '${AMRCAST_MPI_DATA}/ds' --vars dens --uniform")
set_tests_properties(mpi_make_dataset PROPERTIES FIXTURES_SETUP mpi_data)
foreach(P 1 2 3 4 5 6 7 8)
  add_test(NAME mpi_parallel_equals_serial_np${P}
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi/parallel_equals_serial.sh ${PROJECT_BINARY_DIR}/bin ${AMRCAST_MPI_DATA}/ds ${P})
  set_tests_properties(mpi_parallel_equals_serial_np${P} PROPERTIES FIXTURES_REQUIRED mpi_data TIMEOUT 600 RUN_SERIAL ON)
endforeach()
add_test(NAME mpi_failure_on_one_rank COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi/failure.sh ${PROJECT_BINARY_DIR}/bin ${AMRCAST_MPI_DATA}/ds)
set_tests_properties(mpi_failure_on_one_rank PROPERTIES FIXTURES_REQUIRED mpi_data TIMEOUT 120)
# Debian's pyopenvdb (python3-openvdb) lists and reads levels.vdb.
add_test(NAME pyopenvdb_reads_levels_vdb
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python/pyopenvdb_reads_levels.py ${PROJECT_BINARY_DIR}/bin)
set_tests_properties(pyopenvdb_reads_levels_vdb PROPERTIES TIMEOUT 120)
add_test(NAME mpi_series_frames COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi/series.sh ${PROJECT_BINARY_DIR}/bin)
set_tests_properties(mpi_series_frames PROPERTIES TIMEOUT 180)
add_test(NAME mpi_convert_one_file COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi/convert_one_file.sh ${PROJECT_BINARY_DIR}/bin)
set_tests_properties(mpi_convert_one_file PROPERTIES TIMEOUT 600 RUN_SERIAL ON)
# The whole study, small: scripts/reproduce-paper.sh at 64x64 and P <= 2.
if(AMRCAST_BUILD_BENCH)  # it needs bench/machine_probe
  add_test(NAME mpi_reproduce_paper_smoke
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi/reproduce_smoke.sh ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/reproduce-smoke)
  set_tests_properties(mpi_reproduce_paper_smoke PROPERTIES TIMEOUT 600 RUN_SERIAL ON)
endif()
add_subdirectory(fuzz)

amrcast_test(pipeline_tests
  render/render_test_util.cc
  pipeline/extremes_test.cc)
target_link_libraries(pipeline_tests PRIVATE amrcast::render)

# docs/gallery.md's script, small: every picture's command must run.
add_test(NAME gallery_smoke
  COMMAND ${CMAKE_COMMAND} -E env AMRCAST_BUILD=${PROJECT_BINARY_DIR}
          AMRCAST_OUT=${CMAKE_CURRENT_BINARY_DIR}/gallery-smoke
          ${PROJECT_SOURCE_DIR}/scripts/gallery.sh --size 96 --out ${CMAKE_CURRENT_BINARY_DIR}/gallery-smoke/docs)
set_tests_properties(gallery_smoke PROPERTIES TIMEOUT 300)
