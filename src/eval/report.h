// Writing an evaluation (eval/evaluation.h): CSV, JSON and a markdown table, and the side-by-side
// images of the best and worst views. Every file is written atomically.
//
//   eval.csv   view,psnr,ssim,psnr_covered,ssim_covered,coverage,render_ms   (one row per view,
//              then a row named "mean"); PSNR in dB, SSIM and coverage in [0, 1], time in ms
//   eval.json  {"kind", "model", "sources", "prepare_ms", "views": [{"name", "psnr", "ssim",
//              "psnr_covered", "ssim_covered", "coverage", "render_ms"}, ...], "mean": {...}}
//   eval.md    the same table in markdown (coverage in %)
#pragma once

#include <filesystem>
#include <ostream>
#include <string>
#include <vector>

#include "eval/evaluation.h"

namespace vdtm {

// A CSV field, quoted when it holds a comma, quote or newline.
std::string CsvField(const std::string& text);

void WriteEvalCsv(std::ostream& out, const EvalReport& report);
void WriteEvalJson(std::ostream& out, const EvalReport& report);
void WriteEvalMarkdown(std::ostream& out, const EvalReport& report);

// The indices of the best and the worst view by PSNR over covered pixels (over all pixels it
// mostly measures how much of the frame the proxy misses; ties: the first).
// VDTM_CHECKs that the report has views.
std::pair<size_t, size_t> BestAndWorstViews(const EvalReport& report);

// Writes dir/eval.csv, eval.json, eval.md and, re-rendering them, best_<view stem>.png and
// worst_<view stem>.png (ComparisonImage). Creates `dir`. Returns the paths written.
std::vector<std::filesystem::path> WriteEvalReport(const std::filesystem::path& dir,
                                                   const EvalReport& report,
                                                   const PreparedRenderer& prepared,
                                                   const EvalViewSet& views);

}  // namespace vdtm
