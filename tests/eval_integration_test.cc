// `vdtm eval` and `vdtm bench` on a small synthetic capture: the report files and their
// agreement, leave-one-out, epipole consistency through the command, the exact errors, and the
// trade-off table. No test asserts a time.
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include "importers/colmap/colmap_io.h"
#include "synth/synth.h"
#include "test_util.h"
#include "testing/captures.h"

namespace vdtm {
namespace {

namespace fs = std::filesystem;
using test_util::Quote;
using test_util::RunCommand;
using test_util::Vdtm;

// `vdtm synth --photos 12 --size 160x120 --heldout 3 --samples 1`, generated once into the build
// folder. Tests of this file run in parallel processes: each that finds no capture generates one
// into a folder of its own and renames it into place; the first rename wins.
const fs::path& CaptureDir() {
  static const fs::path dir = [] {
    const fs::path d = fs::path(VDTM_BINARY_DIR) / "eval_integration_capture";
    if (!fs::exists(d / "proxy.ply")) {
      SynthOptions options = testing::SmallCapture(12, 160, 120, 3);
      const fs::path mine = d.string() + ".tmp-" + std::to_string(::getpid());
      fs::remove_all(mine);
      GenerateSyntheticCapture(options, mine);
      std::error_code lost_the_race;
      fs::rename(mine, d, lost_the_race);
      if (lost_the_race) fs::remove_all(mine);
    }
    return d;
  }();
  return dir;
}

fs::path HeldOutModel() { return CaptureDir() / "truth/heldout/sparse/0"; }

using CsvRow = std::map<std::string, std::string>;

// A CSV without quoted fields, as rows of column -> value.
std::vector<CsvRow> ReadCsv(const fs::path& path) {
  std::stringstream text(test_util::ReadText(path));
  std::string line;
  std::vector<std::string> header;
  std::vector<CsvRow> rows;
  while (std::getline(text, line)) {
    std::vector<std::string> fields;
    std::stringstream cells(line);
    std::string cell;
    while (std::getline(cells, cell, ',')) fields.push_back(cell);
    if (line.back() == ',') fields.push_back("");
    if (header.empty()) {
      header = fields;
      continue;
    }
    EXPECT_EQ(fields.size(), header.size()) << line;
    CsvRow row;
    for (size_t i = 0; i < header.size() && i < fields.size(); ++i) row[header[i]] = fields[i];
    rows.push_back(row);
  }
  return rows;
}

double Number(const CsvRow& row, const std::string& column) {
  const auto it = row.find(column);
  EXPECT_NE(it, row.end()) << column;
  return it == row.end() ? NAN : std::stod(it->second);
}

std::string Eval(const std::string& args) {
  return Vdtm() + " eval " + Quote(CaptureDir()) + " " + args;
}

TEST(EvalCommand, HeldOutViewsWriteAgreeingReports) {
  test_util::TempDir out("eval_heldout");
  const auto r = RunCommand(Eval("--views " + Quote(HeldOutModel()) + " -o " + Quote(out.path())));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("| **mean** |"), std::string::npos) << r.out;
  const std::vector<CsvRow> rows = ReadCsv(out.path() / "eval.csv");
  Reconstruction heldout = ReadReconstruction(HeldOutModel());
  ASSERT_EQ(rows.size(), heldout.images.size() + 1);
  EXPECT_EQ(rows.back().at("view"), "mean");
  const nlohmann::json json = nlohmann::json::parse(test_util::ReadText(out.path() / "eval.json"));
  EXPECT_EQ(json.at("kind"), "held-out");
  ASSERT_EQ(json.at("views").size(), heldout.images.size());
  double mean_psnr = 0.0;
  for (size_t i = 0; i < rows.size(); ++i) {
    const nlohmann::json& j = i + 1 < rows.size() ? json["views"][i] : json["mean"];
    EXPECT_EQ(j.at("name").get<std::string>(), rows[i].at("view"));
    for (const char* column :
         {"psnr", "ssim", "psnr_covered", "ssim_covered", "coverage", "render_ms"}) {
      const double value = Number(rows[i], column);
      EXPECT_TRUE(std::isfinite(value)) << rows[i].at("view") << " " << column;
      EXPECT_NEAR(value, j.at(column).get<double>(), 1e-3) << rows[i].at("view") << " " << column;
    }
    // All pixels: the sky, which the proxy does not cover, counts as black.
    EXPECT_GT(Number(rows[i], "psnr"), 3.0) << rows[i].at("view");
    EXPECT_GT(Number(rows[i], "psnr_covered"), 15.0) << rows[i].at("view");
    EXPECT_GT(Number(rows[i], "ssim"), 0.0);
    EXPECT_LE(Number(rows[i], "ssim"), 1.0);
    EXPECT_GT(Number(rows[i], "coverage"), 0.3);
    EXPECT_LE(Number(rows[i], "coverage"), 1.0);
    // Over covered pixels only the empty sky no longer counts against the render.
    EXPECT_GE(Number(rows[i], "psnr_covered"), Number(rows[i], "psnr") - 0.5);
    if (i + 1 < rows.size()) mean_psnr += Number(rows[i], "psnr") / heldout.images.size();
  }
  EXPECT_NEAR(Number(rows.back(), "psnr"), mean_psnr, 1e-3);
  EXPECT_TRUE(fs::exists(out.path() / "eval.md"));
  int best = 0, worst = 0;
  for (const auto& entry : fs::directory_iterator(out.path())) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("best_", 0) == 0) ++best;
    if (name.rfind("worst_", 0) == 0) ++worst;
    if (entry.path().extension() == ".png") {
      EXPECT_GT(fs::file_size(entry.path()), 1000u) << name;
    }
  }
  EXPECT_EQ(best, 1);
  EXPECT_EQ(worst, 1);
}

TEST(EvalCommand, LeaveOneOutScoresEveryPhoto) {
  test_util::TempDir out("eval_loo");
  const auto r = RunCommand(Eval("--leave-one-out --scale 0.5 -k 2 -o " + Quote(out.path())));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<CsvRow> rows = ReadCsv(out.path() / "eval.csv");
  ASSERT_EQ(rows.size(), 12u + 1u);
  for (const CsvRow& row : rows) {
    EXPECT_TRUE(std::isfinite(Number(row, "psnr"))) << row.at("view");
    EXPECT_GT(Number(row, "psnr_covered"), 12.0) << row.at("view");
  }
  const nlohmann::json json = nlohmann::json::parse(test_util::ReadText(out.path() / "eval.json"));
  EXPECT_EQ(json.at("kind"), "leave-one-out");
  EXPECT_EQ(json.at("sources"), 12);
}

TEST(EvalCommand, SourcePhotosWithNothingLeftOutAreReproduced) {
  // The project's own model as the views: each camera sits on a source photo (epipole
  // consistency), so the covered, unmasked pixels reproduce the photo. Without exposure
  // compensation: with it, a photo comes back divided by its estimated gain (render_integration_test).
  test_util::TempDir out("eval_epipole");
  const auto r = RunCommand(Eval("--views " + Quote(CaptureDir() / "sparse/0") + " --exposure off -o " +
                                 Quote(out.path())));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<CsvRow> rows = ReadCsv(out.path() / "eval.csv");
  ASSERT_EQ(rows.size(), 12u + 1u);
  for (const CsvRow& row : rows) EXPECT_GE(Number(row, "psnr_covered"), 45.0) << row.at("view");
}

TEST(EvalCommand, ViewsMayNameTheWorkspace) {
  test_util::TempDir out("eval_workspace");
  const auto r = RunCommand(Eval("--views " + Quote(CaptureDir() / "truth/heldout") + " -o " +
                                 Quote(out.path())));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(ReadCsv(out.path() / "eval.csv").size(), 3u + 1u);
}

TEST(EvalCommand, ErrorsNameTheProblem) {
  test_util::TempDir out("eval_errors");
  // Neither mode.
  auto r = RunCommand(Eval("-o " + Quote(out.path() / "a")));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.err, "vdtm: error: eval: nothing to score against: give --views DIR (held-out "
                   "views) or --leave-one-out\n");
  // A --views folder that does not exist.
  const fs::path missing = out.path() / "no_such_model";
  r = RunCommand(Eval("--views " + Quote(missing) + " -o " + Quote(out.path() / "b")));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.err, "vdtm: error: " + missing.string() + ": --views names a folder that does not exist\n");
  // A held-out view whose photograph is missing.
  const fs::path copy = out.path() / "heldout";
  fs::copy(CaptureDir() / "truth/heldout", copy, fs::copy_options::recursive);
  Reconstruction heldout = ReadReconstruction(copy / "sparse/0");
  const std::string name = heldout.images.at(1).name;
  fs::remove(copy / "images" / name);
  r = RunCommand(Eval("--views " + Quote(copy / "sparse/0") + " -o " + Quote(out.path() / "c")));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.err, "vdtm: error: " + (copy / "images" / name).string() + ": truth image of view '" +
                       name + "' not found\n");
  EXPECT_FALSE(fs::exists(out.path() / "c" / "eval.csv"));
  // Both modes.
  r = RunCommand(Eval("--leave-one-out --views " + Quote(HeldOutModel())));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("excludes"), std::string::npos) << r.err;
}

TEST(BenchCommand, WritesTheTradeoffTableAndPlot) {
  test_util::TempDir out("bench");
  const auto r = RunCommand(Vdtm() + " bench " + Quote(CaptureDir()) + " --views " +
                            Quote(HeldOutModel()) + " --modes exact,k1 --repeats 1 -o " +
                            Quote(out.path()));
  if (std::system("command -v gnuplot >/dev/null 2>&1") != 0) {
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_NE(r.err.find("gnuplot"), std::string::npos) << r.err;
    GTEST_SKIP() << "gnuplot is not installed (cmake/setup.sh installs gnuplot-nox)";
  }
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("cores"), std::string::npos);
  const std::vector<CsvRow> rows = ReadCsv(out.path() / "tradeoff.csv");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].at("mode"), "exact");
  EXPECT_EQ(rows[1].at("mode"), "k1");
  EXPECT_EQ(rows[1].at("flags"), "--preselect 0 -k 1");
  int on_frontier = 0;
  for (const CsvRow& row : rows) {
    for (const char* column : {"ms_per_frame", "psnr", "ssim", "psnr_covered", "ssim_covered",
                               "coverage", "prepare_ms"}) {
      EXPECT_TRUE(std::isfinite(Number(row, column))) << row.at("mode") << " " << column;
    }
    EXPECT_GT(Number(row, "psnr_covered"), 15.0);
    const std::string pareto = row.at("pareto");
    EXPECT_TRUE(pareto == "0" || pareto == "1") << pareto;
    on_frontier += pareto == "1";
  }
  EXPECT_GE(on_frontier, 1);  // the fastest and the most accurate are never dominated
  EXPECT_GT(fs::file_size(out.path() / "tradeoff.png"), 1000u);
  EXPECT_TRUE(fs::exists(out.path() / "tradeoff.gp"));
  EXPECT_NE(test_util::ReadText(out.path() / "tradeoff.md").find("| k1 |"), std::string::npos);
  // An unknown mode is an error that lists the known ones.
  const auto bad = RunCommand(Vdtm() + " bench " + Quote(CaptureDir()) + " --modes exact,warp -o " +
                              Quote(out.path() / "bad"));
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("unknown mode 'warp'; known: exact, defaults, k1"), std::string::npos) << bad.err;
}

}  // namespace
}  // namespace vdtm
