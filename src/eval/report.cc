#include "eval/report.h"

#include <cstdio>

#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/format.h"
#include "importers/image_io.h"

namespace vdtm {
namespace {

namespace fs = std::filesystem;

nlohmann::json ScoreJson(const ViewScore& score) {
  return {{"name", score.name},
          {"psnr", score.all.psnr},
          {"ssim", score.all.ssim},
          {"psnr_covered", score.covered.psnr},
          {"ssim_covered", score.covered.ssim},
          {"coverage", score.coverage},
          {"render_ms", score.render_ms}};
}

void CsvRow(std::ostream& out, const ViewScore& s) {
  out << CsvField(s.name) << ',' << Format("%.4f", s.all.psnr) << ','
      << Format("%.6f", s.all.ssim) << ',' << Format("%.4f", s.covered.psnr) << ','
      << Format("%.6f", s.covered.ssim) << ',' << Format("%.6f", s.coverage) << ','
      << Format("%.3f", s.render_ms) << '\n';
}

void MarkdownRow(std::ostream& out, const ViewScore& s, bool bold) {
  const std::string b = bold ? "**" : "";
  out << "| " << b << s.name << b << " | " << Format("%.2f", s.all.psnr) << " | "
      << Format("%.4f", s.all.ssim) << " | " << Format("%.2f", s.covered.psnr) << " | "
      << Format("%.4f", s.covered.ssim) << " | " << Format("%.1f", 100.0 * s.coverage) << " | "
      << Format("%.1f", s.render_ms) << " |\n";
}

std::string Stem(const std::string& name) {
  std::string stem = fs::path(name).stem().string();
  for (char& c : stem) {
    if (c == '/' || c == '\\' || c == ' ') c = '_';
  }
  return stem;
}

}  // namespace

std::string CsvField(const std::string& text) {
  if (text.find_first_of(",\"\n") == std::string::npos) return text;
  std::string quoted = "\"";
  for (char c : text) {
    if (c == '"') quoted += '"';
    quoted += c;
  }
  return quoted + "\"";
}

void WriteEvalCsv(std::ostream& out, const EvalReport& report) {
  out << "view,psnr,ssim,psnr_covered,ssim_covered,coverage,render_ms\n";
  for (const ViewScore& s : report.views) CsvRow(out, s);
  CsvRow(out, report.mean);
}

void WriteEvalJson(std::ostream& out, const EvalReport& report) {
  nlohmann::json json;
  json["kind"] = report.kind;
  json["model"] = report.model_dir.string();
  json["sources"] = report.sources;
  json["prepare_ms"] = report.prepare_ms;
  json["views"] = nlohmann::json::array();
  for (const ViewScore& s : report.views) json["views"].push_back(ScoreJson(s));
  json["mean"] = ScoreJson(report.mean);
  out << json.dump(2) << '\n';
}

void WriteEvalMarkdown(std::ostream& out, const EvalReport& report) {
  out << "| view (" << report.kind << ") | PSNR dB | SSIM | PSNR covered | SSIM covered | "
      << "coverage % | ms |\n";
  out << "|---|---:|---:|---:|---:|---:|---:|\n";
  for (const ViewScore& s : report.views) MarkdownRow(out, s, false);
  MarkdownRow(out, report.mean, true);
}

std::pair<size_t, size_t> BestAndWorstViews(const EvalReport& report) {
  VDTM_CHECK(!report.views.empty());
  size_t best = 0, worst = 0;
  for (size_t i = 1; i < report.views.size(); ++i) {
    if (report.views[i].covered.psnr > report.views[best].covered.psnr) best = i;
    if (report.views[i].covered.psnr < report.views[worst].covered.psnr) worst = i;
  }
  return {best, worst};
}

std::vector<fs::path> WriteEvalReport(const fs::path& dir, const EvalReport& report,
                                      const PreparedRenderer& prepared, const EvalViewSet& views) {
  VDTM_CHECK(report.views.size() == views.views.size());
  std::error_code error;
  fs::create_directories(dir, error);
  if (error) throw InputError(dir.string(), "cannot create the report folder: " + error.message());
  std::vector<fs::path> written = {dir / "eval.csv", dir / "eval.json", dir / "eval.md"};
  WriteFileAtomically(written[0], [&](std::ostream& out) { WriteEvalCsv(out, report); });
  WriteFileAtomically(written[1], [&](std::ostream& out) { WriteEvalJson(out, report); });
  WriteFileAtomically(written[2], [&](std::ostream& out) { WriteEvalMarkdown(out, report); });
  const auto [best, worst] = BestAndWorstViews(report);
  for (const auto& [index, prefix] : {std::pair{best, "best_"}, std::pair{worst, "worst_"}}) {
    const EvalView& view = views.views[index];
    FloatImage rgba;
    EvaluateView(prepared, view, 0, 1, &rgba);
    const fs::path path = dir / (prefix + Stem(view.name) + ".png");
    WriteImageLinear(path, ComparisonImage(rgba, view));
    written.push_back(path);
  }
  return written;
}

}  // namespace vdtm
