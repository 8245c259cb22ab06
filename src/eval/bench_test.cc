#include "eval/bench.h"

#include <cmath>
#include <filesystem>
#include <sstream>
#include <unistd.h>

#include <gtest/gtest.h>

#include "eval/bench_run.h"
#include "eval/report.h"
#include "importers/project.h"
#include "synth/synth.h"
#include "testing/captures.h"

namespace vdtm {
namespace {

BenchRow Row(const std::string& mode, double ms, double psnr_covered, double coverage) {
  BenchRow row;
  row.mode = mode;
  row.ms_per_frame = ms;
  row.mean.covered.psnr = psnr_covered;
  row.mean.coverage = coverage;
  return row;
}

TEST(BenchPareto, KeepsTheRowsNoOtherDominates) {
  std::vector<BenchRow> rows = {Row("exact", 100, 30.0, 0.8), Row("fast", 20, 29.5, 0.8),
                                Row("slow_worse", 120, 29.0, 0.8), Row("fastest", 5, 25.0, 0.8),
                                Row("same_as_fast_but_slower", 25, 29.5, 0.8)};
  MarkParetoFrontier(&rows);
  EXPECT_TRUE(rows[0].pareto);
  EXPECT_TRUE(rows[1].pareto);
  EXPECT_FALSE(rows[2].pareto);
  EXPECT_TRUE(rows[3].pareto);
  EXPECT_FALSE(rows[4].pareto);
}

TEST(BenchPareto, LeavingPixelsEmptyDoesNotWin) {
  // "holes" is faster and scores better over the pixels it covers, but covers less: it cannot
  // push the exact mode off the frontier (and joins it only as a less-covering trade).
  std::vector<BenchRow> rows = {Row("exact", 100, 30.0, 0.8), Row("holes", 50, 35.0, 0.6)};
  MarkParetoFrontier(&rows);
  EXPECT_TRUE(rows[0].pareto);
  EXPECT_TRUE(rows[1].pareto);
  rows.push_back(Row("better", 40, 36.0, 0.8));
  MarkParetoFrontier(&rows);
  EXPECT_FALSE(rows[0].pareto);
  EXPECT_FALSE(rows[1].pareto);
  EXPECT_TRUE(rows[2].pareto);
}

TEST(BenchTables, CsvHasTheColumnsAndQuotesFields) {
  std::vector<BenchRow> rows = {Row("exact", 100, 30.0, 0.8), Row("k1", 50, 29.0, 0.8)};
  rows[1].flags = "-k 1";
  MarkParetoFrontier(&rows);
  std::ostringstream csv;
  WriteTradeoffCsv(csv, rows);
  EXPECT_EQ(csv.str().substr(0, csv.str().find('\n')),
            "mode,flags,ms_per_frame,psnr,ssim,psnr_covered,ssim_covered,coverage,prepare_ms,"
            "pareto");
  EXPECT_NE(csv.str().find("\nk1,-k 1,50.000,"), std::string::npos) << csv.str();
  EXPECT_EQ(CsvField("a,b"), "\"a,b\"");
  EXPECT_EQ(CsvField("say \"x\""), "\"say \"\"x\"\"\"");
  EXPECT_EQ(CsvField("plain"), "plain");
}

TEST(BenchTables, GnuplotScriptLabelsEveryModeAndDrawsTheFrontier) {
  std::vector<BenchRow> rows = {Row("exact", 100, 30.0, 0.8), Row("k1", 50, 29.0, 0.8),
                                Row("o'dd", 200, 20.0, 0.8)};
  MarkParetoFrontier(&rows);
  const std::string gp = TradeoffGnuplotScript(rows, "it's a title", "tradeoff.png");
  EXPECT_NE(gp.find("set title 'it''s a title'"), std::string::npos);
  EXPECT_NE(gp.find("\nexact 100.0000 30.0000 1\n"), std::string::npos) << gp;
  EXPECT_NE(gp.find("\no_dd 200.0000 20.0000 0\n"), std::string::npos) << gp;
  EXPECT_NE(gp.find("$frontier << EOD\n50.0000 29.0000\n100.0000 30.0000\nEOD"),
            std::string::npos)
      << gp;
  EXPECT_NE(gp.find("outfile = 'tradeoff.png'"), std::string::npos);
}

TEST(BenchModes, NamesAreUniqueAndExactComesFirst) {
  const std::vector<BenchMode>& modes = DefaultBenchModes();
  ASSERT_FALSE(modes.empty());
  EXPECT_EQ(modes[0].name, "exact");
  EXPECT_EQ(modes[0].flags, "--preselect 0");
  for (size_t i = 0; i < modes.size(); ++i) {
    for (size_t j = i + 1; j < modes.size(); ++j) EXPECT_NE(modes[i].name, modes[j].name);
  }
}

// The benchmark runs without the command: on a small synthetic capture's held-out views, one row
// per mode in the order given, with finite, plausible figures.
TEST(BenchRun, ScoresEveryModeOnTheHeldOutViews) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("vdtm_bench_run_" + std::to_string(getpid()));
  fs::remove_all(dir);
  GenerateSyntheticCapture(testing::SmallCapture(8, 96, 64, 2), dir);
  ProjectOptions project_options;
  project_options.project_dir = dir;
  const Project project = LoadProject(project_options);
  ASSERT_TRUE(project.mesh.has_value());
  const std::unique_ptr<ProjectSources> sources = LoadProjectSources(project);
  const EvalViewSet views = LoadHeldOutViews(dir / "truth/heldout/sparse/0", {}, EvalSize{});
  ASSERT_EQ(views.views.size(), 2u);
  std::vector<BenchRunMode> modes(2);
  modes[0].mode = {"exact", "--preselect 0", ""};
  modes[0].options.preselect = 0;
  modes[1].mode = {"weights_vertex", "--preselect 0 --weights vertex", ""};
  modes[1].options.preselect = 0;
  modes[1].options.weights = WeightMode::kVertex;
  int heard = 0;
  const std::vector<BenchRow> rows = RunBenchModes(
      *project.mesh, *sources, views, modes, 1, [](int) { return SourceStoreOptions{}; },
      [&](const BenchRow&) { ++heard; });
  fs::remove_all(dir);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(heard, 2);
  for (size_t m = 0; m < rows.size(); ++m) {
    EXPECT_EQ(rows[m].mode, modes[m].mode.name);
    EXPECT_EQ(rows[m].flags, modes[m].mode.flags);
    EXPECT_TRUE(std::isfinite(rows[m].ms_per_frame) && rows[m].ms_per_frame > 0.0) << rows[m].mode;
    EXPECT_TRUE(std::isfinite(rows[m].mean.covered.psnr) && rows[m].mean.covered.psnr > 10.0) << rows[m].mode;
    EXPECT_GT(rows[m].mean.covered.ssim, 0.0) << rows[m].mode;
    EXPECT_GT(rows[m].mean.coverage, 0.3) << rows[m].mode;
    EXPECT_LE(rows[m].mean.coverage, 1.0) << rows[m].mode;
  }
}

}  // namespace
}  // namespace vdtm
