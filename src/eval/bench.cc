#include "eval/bench.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include "core/format.h"
#include "eval/report.h"

namespace vdtm {
namespace {

// A gnuplot string literal (single quotes: no escapes but '' for ').
std::string GnuplotString(const std::string& text) {
  std::string quoted = "'";
  for (char c : text) {
    if (c == '\'') quoted += '\'';
    quoted += c;
  }
  return quoted + "'";
}

// A name usable in a datablock name and as a whitespace-free data label.
std::string Token(const std::string& text) {
  std::string token;
  for (char c : text) token += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  return token.empty() ? "_" : token;
}

std::string ScriptHeader(const std::string& png_name, const char* size) {
  std::ostringstream gp;
  gp << "# Written by `vdtm bench`; `gnuplot " << png_name.substr(0, png_name.rfind('.'))
     << ".gp` in this folder redraws " << png_name << ".\n"
     << "if (!exists(\"outfile\")) outfile = " << GnuplotString(png_name) << "\n"
     << "set terminal pngcairo size " << size << " font ',11'\n"
     << "set output outfile\n"
     << "set termoption noenhanced\n"
     << "set grid\n";
  return gp.str();
}

}  // namespace

const std::vector<BenchMode>& DefaultBenchModes() {
  // Every mode but the pre-selection ones keeps all photos as candidates (--preselect 0), so
  // that each row differs from the exact method in one option only.
  static const std::vector<BenchMode> kModes = {
      {"exact", "--preselect 0", "every photo at every pixel, k = 4, thesis fitness (the method)"},
      {"defaults", "",
       "vdtm render's defaults (pre-selection auto: " +
           std::to_string(RenderOptions().PreselectCap()) + " photos)"},
      {"k1", "--preselect 0 -k 1", "one photo per pixel"},
      {"k2", "--preselect 0 -k 2", "two photos per pixel"},
      {"k8", "--preselect 0 -k 8", "eight photos per pixel"},
      {"angle", "--preselect 0 --fitness angle", "plain angle instead of the thesis penalty"},
      {"depth_half", "--preselect 0 --depth-scale 0.5", "depth maps at 1/2 resolution"},
      {"depth_quarter", "--preselect 0 --depth-scale 0.25", "depth maps at 1/4 resolution"},
      {"no_mipmaps", "--preselect 0 --no-mipmaps", "photos sampled at full resolution, no pyramid"},
      {"supersample2", "--preselect 0 --supersample 2", "2x2 supersampled output"},
      {"weights_vertex", "--preselect 0 --weights vertex", "weights per vertex, interpolated"},
      {"weights_face", "--preselect 0 --weights face", "weights per face centre"},
      {"weights_subdivided", "--preselect 0 --weights subdivided --subdivide 4",
       "weights on a 4 x 4 subdivision of each face, interpolated"},
      {"preselect", "--preselect 8", "8 candidate photos pre-selected per frame"},
      {"preselect4", "--preselect 4", "4 candidate photos pre-selected per frame"},
      {"k2_depth_half", "--preselect 0 -k 2 --depth-scale 0.5", "k = 2, depth maps at 1/2"},
      {"k2_face", "--preselect 0 -k 2 --weights face", "k = 2, weights per face centre"},
      {"k2_subdivided", "--preselect 0 -k 2 --weights subdivided --subdivide 4",
       "k = 2, weights on a 4 x 4 subdivision"},
      {"fast", "-k 2 --depth-scale 0.5 --weights face --preselect 8",
       "k = 2, depth 1/2, face weights, 8 pre-selected photos"},
      {"cheap", "-k 2 --depth-scale 0.5 --weights vertex --preselect 8",
       "k = 2, depth 1/2, vertex weights, 8 pre-selected photos"},
      {"cheapest", "-k 1 --depth-scale 0.25 --weights face --preselect 4",
       "k = 1, depth 1/4, face weights, 4 pre-selected photos"},
      {"nearest", "--preselect 0 --blend nearest",
       "baseline: the one nearest photo for the whole frame"},
      {"average", "--preselect 0 --blend average",
       "baseline: unweighted mean of the photos that see a point"},
  };
  return kModes;
}

void MarkParetoFrontier(std::vector<BenchRow>* rows) {
  for (BenchRow& a : *rows) {
    a.pareto = true;
    for (const BenchRow& b : *rows) {
      if (&a == &b) continue;
      // Coverage within 0.01% counts as equal (resampling noise), not as an advantage.
      const bool no_worse = b.ms_per_frame <= a.ms_per_frame &&
                            b.mean.covered.psnr >= a.mean.covered.psnr &&
                            b.mean.coverage >= a.mean.coverage - 1e-4;
      const bool better = b.ms_per_frame < a.ms_per_frame ||
                          b.mean.covered.psnr > a.mean.covered.psnr ||
                          b.mean.coverage > a.mean.coverage + 1e-4;
      if (no_worse && better) {
        a.pareto = false;
        break;
      }
    }
  }
}

void WriteTradeoffCsv(std::ostream& out, const std::vector<BenchRow>& rows) {
  out << "mode,flags,ms_per_frame,psnr,ssim,psnr_covered,ssim_covered,coverage,prepare_ms,"
         "pareto\n";
  for (const BenchRow& r : rows) {
    out << CsvField(r.mode) << ',' << CsvField(r.flags) << ',' << Format("%.3f", r.ms_per_frame)
        << ',' << Format("%.4f", r.mean.all.psnr) << ',' << Format("%.6f", r.mean.all.ssim) << ','
        << Format("%.4f", r.mean.covered.psnr) << ',' << Format("%.6f", r.mean.covered.ssim)
        << ',' << Format("%.6f", r.mean.coverage) << ',' << Format("%.1f", r.prepare_ms) << ','
        << (r.pareto ? 1 : 0) << '\n';
  }
}

void WriteTradeoffMarkdown(std::ostream& out, const std::vector<BenchRow>& rows,
                           const std::string& reference) {
  const BenchRow* ref = nullptr;
  for (const BenchRow& r : rows) {
    if (r.mode == reference) ref = &r;
  }
  out << "| mode | flags | ms/frame | speed-up | PSNR covered dB | ΔPSNR | SSIM covered | "
         "coverage % | PSNR all dB | SSIM all | prepare ms | Pareto |\n"
      << "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|:---:|\n";
  for (const BenchRow& r : rows) {
    out << "| " << r.mode << " | " << (r.flags.empty() ? "(defaults)" : "`" + r.flags + "`")
        << " | " << Format("%.1f", r.ms_per_frame) << " | "
        << (ref ? Format("%.2f×", ref->ms_per_frame / r.ms_per_frame) : "") << " | "
        << Format("%.2f", r.mean.covered.psnr) << " | "
        << (ref ? Format("%+.2f", r.mean.covered.psnr - ref->mean.covered.psnr) : "") << " | "
        << Format("%.4f", r.mean.covered.ssim) << " | " << Format("%.1f", 100.0 * r.mean.coverage)
        << " | " << Format("%.2f", r.mean.all.psnr) << " | " << Format("%.4f", r.mean.all.ssim)
        << " | " << Format("%.0f", r.prepare_ms) << " | " << (r.pareto ? "●" : "") << " |\n";
  }
}

std::string TradeoffGnuplotScript(const std::vector<BenchRow>& rows, const std::string& title,
                                  const std::string& png_name) {
  std::ostringstream gp;
  gp << ScriptHeader(png_name, "1200,800")
     << "set title " << GnuplotString(title) << "\n"
     << "set xlabel 'ms per frame (median of repeats, log scale)'\n"
     << "set ylabel 'PSNR dB over covered pixels (mean over the views)'\n"
     << "set logscale x\n"
     << "set offsets 0, 0, graph 0.08, graph 0.08\n"
     << "set key bottom right\n";
  double lo = 1e300, hi = 0.0;
  for (const BenchRow& r : rows) {
    lo = std::min(lo, r.ms_per_frame);
    hi = std::max(hi, r.ms_per_frame);
  }
  if (!rows.empty()) {
    lo /= 1.3;
    hi *= 1.6;
    gp << "set xrange [" << Format("%.4g", lo) << ":" << Format("%.4g", hi) << "]\n";
    // 1-2-5 tics: gnuplot labels only the decades of a log axis.
    std::string tics;
    for (double decade = std::pow(10.0, std::floor(std::log10(lo))); decade <= hi; decade *= 10) {
      for (double m : {1.0, 2.0, 5.0}) {
        if (m * decade >= lo && m * decade <= hi) {
          tics += (tics.empty() ? "" : ", ") + Format("%g", m * decade);
        }
      }
    }
    if (!tics.empty()) gp << "set xtics (" << tics << ")\n";
  }
  gp << "$modes << EOD\n";
  for (const BenchRow& r : rows) {
    gp << Token(r.mode) << ' ' << Format("%.4f", r.ms_per_frame) << ' '
       << Format("%.4f", r.mean.covered.psnr) << ' ' << (r.pareto ? 1 : 0) << '\n';
  }
  gp << "EOD\n";
  std::vector<const BenchRow*> frontier;
  for (const BenchRow& r : rows) {
    if (r.pareto) frontier.push_back(&r);
  }
  std::sort(frontier.begin(), frontier.end(),
            [](const BenchRow* a, const BenchRow* b) { return a->ms_per_frame < b->ms_per_frame; });
  gp << "$frontier << EOD\n";
  for (const BenchRow* r : frontier) {
    gp << Format("%.4f", r->ms_per_frame) << ' ' << Format("%.4f", r->mean.covered.psnr) << '\n';
  }
  gp << "EOD\n"
     << "plot $frontier using 1:2 with linespoints lw 2 lc rgb '#d62728' pt 6 ps 2.2 "
        "title 'Pareto frontier', \\\n"
     << "     $modes using 2:3 with points pt 7 ps 1.2 lc rgb '#1f77b4' title 'mode', \\\n"
     << "     $modes using 2:3:1 with labels left offset 0.9,0.6 font ',10' notitle\n";
  return gp.str();
}

void WriteScalingCsv(std::ostream& out, const std::vector<ScalingRow>& rows) {
  out << "sweep,mode,photos,width,height,megapixels,ms_per_frame,prepare_ms\n";
  for (const ScalingRow& r : rows) {
    out << r.sweep << ',' << CsvField(r.mode) << ',' << r.photos << ',' << r.width << ','
        << r.height << ',' << Format("%.4f", r.megapixels()) << ','
        << Format("%.3f", r.ms_per_frame) << ',' << Format("%.1f", r.prepare_ms) << '\n';
  }
}

void WriteScalingMarkdown(std::ostream& out, const std::vector<ScalingRow>& rows) {
  for (const char* sweep : {"pixels", "photos"}) {
    std::vector<const ScalingRow*> selected;
    for (const ScalingRow& r : rows) {
      if (r.sweep == sweep) selected.push_back(&r);
    }
    if (selected.empty()) continue;
    out << (std::string(sweep) == "pixels" ? "Frame time against output pixels\n\n"
                                           : "Frame time against the number of photos\n\n");
    out << "| mode | photos | size | MP | ms/frame | ms per MP | prepare ms |\n"
        << "|---|---:|---:|---:|---:|---:|---:|\n";
    for (const ScalingRow* r : selected) {
      out << "| " << r->mode << " | " << r->photos << " | " << r->width << "×" << r->height
          << " | " << Format("%.2f", r->megapixels()) << " | " << Format("%.1f", r->ms_per_frame)
          << " | " << Format("%.1f", r->ms_per_frame / r->megapixels()) << " | "
          << Format("%.0f", r->prepare_ms) << " |\n";
    }
    out << '\n';
    if (std::string(sweep) != "photos") continue;
    // The growth from 24 to 96 photos (the question for pre-selection).
    std::map<std::string, std::pair<double, double>> growth;  // mode -> (ms at 24, ms at 96)
    for (const ScalingRow* r : selected) {
      if (r->photos == 24) growth[r->mode].first = r->ms_per_frame;
      if (r->photos == 96) growth[r->mode].second = r->ms_per_frame;
    }
    for (const auto& [mode, ms] : growth) {
      if (ms.first > 0.0 && ms.second > 0.0) {
        out << "- " << mode << ": 24 → 96 photos, frame time ×" << Format("%.2f", ms.second / ms.first)
            << "\n";
      }
    }
    out << '\n';
  }
}

std::string ScalingGnuplotScript(const std::vector<ScalingRow>& rows, const std::string& title,
                                 const std::string& png_name) {
  std::ostringstream gp;
  gp << ScriptHeader(png_name, "1400,600");
  std::map<std::string, std::vector<std::string>> modes_of;  // sweep -> modes, first-seen order
  for (const ScalingRow& r : rows) {
    std::vector<std::string>& modes = modes_of[r.sweep];
    if (std::find(modes.begin(), modes.end(), r.mode) == modes.end()) modes.push_back(r.mode);
  }
  for (const auto& [sweep, modes] : modes_of) {
    for (const std::string& mode : modes) {
      gp << "$" << sweep << "_" << Token(mode) << " << EOD\n";
      for (const ScalingRow& r : rows) {
        if (r.sweep == sweep && r.mode == mode) {
          gp << Format("%.4f", r.megapixels()) << ' ' << r.photos << ' '
             << Format("%.4f", r.ms_per_frame) << '\n';
        }
      }
      gp << "EOD\n";
    }
  }
  const int panels = static_cast<int>(modes_of.size());
  gp << "set multiplot layout 1," << std::max(1, panels) << " title " << GnuplotString(title)
     << "\n"
     << "set key top left\n"
     << "set ylabel 'ms per frame (median)'\n";
  for (const auto& [sweep, modes] : modes_of) {
    const bool pixels = sweep == "pixels";
    gp << "set xlabel " << (pixels ? "'output megapixels'" : "'photos in the capture'") << "\n"
       << "plot ";
    for (size_t i = 0; i < modes.size(); ++i) {
      gp << (i ? ", \\\n     " : "") << "$" << sweep << "_" << Token(modes[i])
         << (pixels ? " using 1:3" : " using 2:3") << " with linespoints lw 2 pt 7 title "
         << GnuplotString(modes[i]);
    }
    gp << "\n";
  }
  gp << "unset multiplot\n";
  return gp.str();
}

}  // namespace vdtm
