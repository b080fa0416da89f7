// amrcast-report storage; see storage_report.h.
#include "report/storage_report.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "common/error.h"
#include "common/progress.h"

namespace amrcast::report {

StorageReport storageReport(const dataset::Manifest& m) {
  const dataset::StorageTable& t = m.storage;
  const double uniformU8 = t.uniformU8Bytes;
  const Index3 n = m.blockSize;
  const Index3 u = m.uniformLattice;
  char nb[64], cellsF[64], vertsF[64], latticeF[96];
  std::snprintf(nb, sizeof nb, "%lld", static_cast<long long>(m.blocks));
  std::snprintf(cellsF, sizeof cellsF, "%lld", static_cast<long long>(n.i * n.j * n.k));
  // A 2D block stores one layer of vertices, and the uniform mesh is a plane.
  const bool twoD = m.dims == 2;
  std::snprintf(vertsF, sizeof vertsF, "%lld",
                static_cast<long long>((n.i + 1) * (n.j + 1) * (twoD ? 1 : n.k + 1)));
  if (twoD) {
    std::snprintf(latticeF, sizeof latticeF, "%lld×%lld", static_cast<long long>(u.i),
                  static_cast<long long>(u.j));
  } else {
    std::snprintf(latticeF, sizeof latticeF, "%lld×%lld×%lld", static_cast<long long>(u.i),
                  static_cast<long long>(u.j), static_cast<long long>(u.k));
  }
  const char* mesh = twoD ? "uniform plane" : "uniform mesh";
  struct Row {
    std::string form, formula;
    double formulaBytes;
    double measured;  // < 0: not written
  };
  const double measuredUniformQ8 = t.uniformQ8Bytes.value_or(-1);
  const double measuredUniformVdb = t.uniformVdbBytes.value_or(-1);
  std::vector<Row> rows = {
      {std::string(mesh) + ", float32 vertices", std::string(latticeF) + " · 4",
       t.uniformFloatBytes, measuredUniformVdb},
      {std::string(mesh) + ", uint8 vertices", latticeF, uniformU8, measuredUniformQ8},
      {"AMR blocks, float32 cells", std::string(nb) + " · " + cellsF + " · 4", t.cellFloatBytes,
       -1},
      {"AMR blocks, float32 vertices", std::string(nb) + " · " + vertsF + " · 4",
       t.vertexFloatBytes, t.vdbBytes},
      {"AMR blocks, uint8 vertices (.q8 cache)", std::string(nb) + " · " + vertsF, t.vertexU8Bytes,
       t.q8Bytes},
  };
  if (t.f32Bytes)
    rows.insert(rows.end() - 1,
                {"AMR blocks, float32 vertices (.f32 cache)",
                 std::string(nb) + " · " + vertsF + " · 4", t.vertexFloatBytes, *t.f32Bytes});
  std::ostringstream md, csv;
  md << "# Storage: " << m.folder << "\n\n"
     << m.blocks << " blocks (" << m.leaves << " leaves) in " << m.levels << " levels of " << n.i
     << "×" << n.j;
  if (!twoD) md << "×" << n.k;
  md << " cells" << (twoD ? " (2D)" : "") << "; the " << mesh << " at the finest level has "
     << latticeF << " vertices. "
     << "Sizes are per variable. Measured: the uniform float row is `uniform-<var>.vdb` (OpenVDB, "
     << "compressed) when written, the AMR float-vertex row is `levels.vdb` per variable (OpenVDB, "
        "with "
     << "topology grids)" << (t.f32Bytes ? ", the `.f32` row the float brick caches" : "")
     << ", the uint8 rows are the `.q8` files ("
     << (m.options.compress == "none"
             ? std::string("header, table, 64-byte-aligned bricks")
             : "header, table, bricks compressed one by one with " + m.options.compress +
                   " (Blosc), constant bricks as one value; the formula is the raw size")
     << ").\n\n";
  md << "| form | formula | bytes (formula) | bytes (measured) | uniform uint8 ÷ this "
        "|\n|---|---|---:|---:|---:|\n";
  csv << "form,formula,formula_bytes,measured_bytes,uniform_u8_over_this\n";
  for (const Row& r : rows) {
    const double base = r.measured >= 0 ? r.measured : r.formulaBytes;
    char ratio[32];
    std::snprintf(ratio, sizeof ratio, "%.1f", uniformU8 / base);
    md << "| " << r.form << " | " << r.formula << " | " << formatBytes(r.formulaBytes) << " | "
       << (r.measured >= 0 ? formatBytes(r.measured) : std::string("—")) << " | " << ratio
       << " |\n";
    char line[512];
    std::snprintf(line, sizeof line, "\"%s\",\"%s\",%.0f,%s,%.3f\n", r.form.c_str(),
                  r.formula.c_str(), r.formulaBytes,
                  r.measured >= 0 ? std::to_string(static_cast<long long>(r.measured)).c_str() : "",
                  uniformU8 / base);
    csv << line;
  }
  const double q8 = t.q8Bytes;
  char summary[512];
  std::snprintf(summary, sizeof summary,
                "\nThe 8-bit brick cache is %.3f%% of the 8-bit %s: storage reduced %.3g× "
                "(paper: about 800× for its 361-block, 7-level bow shock). In cells, the %s holds "
                "%.3g× as many as the AMR blocks.\n",
                100.0 * q8 / uniformU8, mesh, uniformU8 / q8, mesh, t.ratioUniformCellsToAmrCells);
  md << summary;
  return {md.str(), csv.str()};
}

}  // namespace amrcast::report
