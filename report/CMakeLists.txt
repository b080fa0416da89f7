# Reports built from what the tools write: storage (manifests), timings, the scaling model,
# the speed–accuracy sweep, and plots.
add_library(amrcast_report
  plot.cc
  reports.cc
  scaling_model.cc
  storage_report.cc
  timings.cc
)
add_library(amrcast::report ALIAS amrcast_report)
target_include_directories(amrcast_report PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(amrcast_report PUBLIC amrcast::common amrcast::render
  PRIVATE nlohmann_json::nlohmann_json amrcast::warnings)
target_compile_definitions(amrcast_report PRIVATE
  AMRCAST_PLOT_SCRIPT="${PROJECT_SOURCE_DIR}/scripts/plot.py")
