# Reports built from what the tools write: storage (manifests), timings, the scaling model,
# the speed–accuracy sweep, and plots.
amrcast_library(report
  SOURCES plot.cc reports.cc scaling_model.cc storage_report.cc timings.cc
  PUBLIC amrcast::render)
target_compile_definitions(amrcast_report PRIVATE
  AMRCAST_PLOT_SCRIPT="${PROJECT_SOURCE_DIR}/scripts/plot.py")
