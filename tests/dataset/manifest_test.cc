// manifest.json: one type writes and reads it, so what is written reads back field for field,
// and a damaged or foreign manifest is refused naming the field.
#include "dataset/manifest.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "common/error.h"
#include "convert/conversion.h"
#include "flash/flash_file.h"
#include "synth/datasets.h"
#include "tests/test_util.h"

namespace amrcast::dataset {
namespace {

Manifest sample() {
  Manifest m;
  m.created = "2026-12-16T10:00:00Z";
  m.command = "amrcast-convert in -o out";
  m.input = {"/data/in", 1234, 0xdeadbeef, 9, "FLASH 4.4", "plot", "float32", 0.25, 17};
  m.options = {{"dens", "pres"}, "log", 1e-9, true, {"dens"}, true, "clamp", true, 1u << 30, 2};
  m.vertexMode = "average";
  m.domain = {{-1, -2, -3}, {1, 2, 3.5}};
  m.rootBlocks = {2, 1, 1};
  m.blockSize = {8, 4, 2};
  m.uniformLattice = {33, 17, 9};
  m.levels = 2;
  m.blocks = 10;
  m.leaves = 9;
  m.perLevel = {{1, 2, 1, {1, 4, 6.5}}, {2, 8, 8, {0.5, 2, 3.25}}};
  ManifestVariable v;
  v.name = "dens";
  v.cellMin = 0.5f, v.cellMax = 2.25f, v.vertexMin = 0.5f, v.vertexMax = 2.125f;
  v.nonFiniteRepaired = 3;
  v.parentMaxDifference = 1e-7;
  v.mapping = "log";
  v.quantMin = 0.5, v.quantMax = 2.125, v.quantFloor = 1e-9, v.quantStep = 0.01;
  v.q8File = "dens.q8", v.q8Bytes = 900;
  v.uniformQ8File = "uniform-dens.q8", v.uniformQ8Bytes = 5000;
  v.uniformVdbFile = "uniform-dens.vdb", v.uniformVdbBytes = 7000;
  ManifestVariable p = v;
  p.name = "pres", p.mapping = "linear", p.q8File = "pres.q8";
  p.uniformQ8File.clear(), p.uniformVdbFile.clear(), p.uniformQ8Bytes = p.uniformVdbBytes = 0;
  m.variables = {v, p};
  m.outputs = {{"dens.q8", 900}, {"levels.vdb", 4000}};
  m.storage.blocks = 10, m.storage.leaves = 9, m.storage.levels = 2;
  m.storage.blockCells = 64, m.storage.blockVertices = 135;
  m.storage.q8Bytes = 900, m.storage.uniformU8Bytes = 5049, m.storage.ratioUniformU8ToQ8 = 5.61;
  m.storage.uniformQ8Bytes = 5000;
  m.timings = {0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 2.1};
  m.peakRssBytes = 123456789;
  return m;
}

TEST(Manifest, RoundTripsEveryField) {
  const Manifest m = sample();
  const std::string text = toJson(m);
  const Manifest r = parseManifest(text, "ds");
  EXPECT_EQ(toJson(r), text);  // every written field is read back
  EXPECT_EQ(r.folder, "ds");
  EXPECT_EQ(r.input.crc32, 0xdeadbeefu);
  EXPECT_EQ(r.options.uniformVariables, std::vector<std::string>{"dens"});
  EXPECT_EQ(r.vertexMode, "average");
  EXPECT_EQ(r.perLevel[1].cellSize.z, 3.25);
  ASSERT_EQ(r.variables.size(), 2u);
  EXPECT_EQ(r.variable("dens")->uniformVdbFile, "uniform-dens.vdb");
  EXPECT_TRUE(r.variable("pres")->uniformQ8File.empty());
  ASSERT_TRUE(r.storage.uniformQ8Bytes.has_value());
  EXPECT_EQ(*r.storage.uniformQ8Bytes, 5000);
  EXPECT_FALSE(r.storage.uniformVdbBytes.has_value());
  EXPECT_EQ(r.timings.total, 2.1);
  EXPECT_EQ(r.peakRssBytes, 123456789u);
}

TEST(Manifest, WhatConversionWritesReadsBackUnchanged) {
  const std::string dir = test::scratchDir("manifest");
  flash::writeFlash(dir + "/in.h5", synth::sedov({}));
  convert::ConvertOptions o;
  o.input = dir + "/in.h5";
  o.output = dir + "/ds";
  o.uniform = true;
  o.progress = false;
  const convert::ConvertResult c = convert::convertDataset(o);
  const Manifest m = readManifest(dir + "/ds");
  EXPECT_EQ(m.text, c.manifestJson);
  EXPECT_EQ(toJson(m), m.text);
  EXPECT_EQ(m.variable("dens")->uniformQ8File, "uniform-dens.q8");
}

std::string messageOf(const nlohmann::json& j) {
  try {
    parseManifest(j.dump(), "ds");
  } catch (const FormatError& e) {
    return e.what();
  }
  return "accepted";
}

TEST(Manifest, RefusesDamageNamingTheField) {
  const nlohmann::json good = nlohmann::json::parse(toJson(sample()));
  nlohmann::json j = good;
  j["version"] = 1;
  EXPECT_EQ(messageOf(j),
            "ds: manifest.json: version: version 1 is not supported (this amrcast reads version "
            "2)");
  j = good;
  j["variables"][1]["files"]["q8"] = "../elsewhere.q8";
  EXPECT_EQ(messageOf(j),
            "ds: manifest.json: variables[1].files.q8: not a file name inside the dataset");
  j = good;
  j["storage"].erase("q8_bytes");
  EXPECT_EQ(messageOf(j), "ds: manifest.json: storage.q8_bytes: missing");
  j = good;
  j["domain"]["hi"][0] = -5;
  EXPECT_EQ(messageOf(j), "ds: manifest.json: domain: not a box");
  EXPECT_EQ(messageOf(nlohmann::json::array()), "ds: manifest.json: not a JSON object");
}

}  // namespace
}  // namespace amrcast::dataset
