// The speed/accuracy benchmark's tables (thesis §6.7, Debevec, Yu, Borshukov 1998, Buehler et
// al. 2001 ULR: the cheaper ways to blend): the named modes, the Pareto frontier, and the
// writers of tradeoff.{csv,md,gp} and scaling.{csv,md,gp}. Running the modes is `vdtm bench`
// (src/cli/bench.cc); the library reads no flags.
//
//   tradeoff.csv  mode,flags,ms_per_frame,psnr,ssim,psnr_covered,ssim_covered,coverage,
//                 prepare_ms,pareto   (ms: median render time per view, mean over the views;
//                 accuracy: means over the views; pareto 1 = on the Pareto frontier, see
//                 MarkParetoFrontier)
//   scaling.csv   sweep,mode,photos,width,height,megapixels,ms_per_frame,prepare_ms
//                 (sweep "pixels": output size varies; sweep "photos": the capture size varies)
#pragma once

#include <ostream>
#include <string>
#include <vector>

#include "eval/evaluation.h"

namespace vdtm {

// A mode is a name and the render flags (as `vdtm render` takes them) that select it.
struct BenchMode {
  std::string name;
  std::string flags;
  std::string what;  // one line for the table
};

// Every mode `vdtm bench` runs by default: the exact method first, then one cheaper option at a
// time, the baselines, and combinations of the cheap ones.
const std::vector<BenchMode>& DefaultBenchModes();

struct BenchRow {
  std::string mode;
  std::string flags;
  double ms_per_frame = 0.0;
  double prepare_ms = 0.0;
  ViewScore mean;
  bool pareto = false;
};

// Sets `pareto` on the rows no other row dominates. Accuracy is PSNR over the covered pixels
// (PSNR over all pixels is dominated by what no proxy covers, e.g. the sky, the same for every
// mode), so coverage is a third objective: b dominates a when it is at least as fast, as
// accurate and as covering, and strictly better in one; a mode cannot join the frontier by
// leaving pixels empty.
void MarkParetoFrontier(std::vector<BenchRow>* rows);

void WriteTradeoffCsv(std::ostream& out, const std::vector<BenchRow>& rows);
// Speed-up and PSNR difference are relative to the row named `reference` (when present).
void WriteTradeoffMarkdown(std::ostream& out, const std::vector<BenchRow>& rows,
                           const std::string& reference = "exact");
// A self-contained gnuplot script (data inline) drawing covered PSNR against ms per frame, the Pareto
// frontier as a line, each point labelled; it writes the PNG named by the gnuplot variable
// `outfile` (default `png_name`, relative to where gnuplot runs).
std::string TradeoffGnuplotScript(const std::vector<BenchRow>& rows, const std::string& title,
                                  const std::string& png_name);

struct ScalingRow {
  std::string sweep;  // "pixels" or "photos"
  std::string mode;
  int photos = 0;
  int width = 0;
  int height = 0;
  double ms_per_frame = 0.0;
  double prepare_ms = 0.0;
  double megapixels() const { return width * static_cast<double>(height) / 1e6; }
};

void WriteScalingCsv(std::ostream& out, const std::vector<ScalingRow>& rows);
void WriteScalingMarkdown(std::ostream& out, const std::vector<ScalingRow>& rows);
// Two panels: ms per frame against megapixels, and against the number of photos; one line per
// mode. Same `outfile` convention as TradeoffGnuplotScript.
std::string ScalingGnuplotScript(const std::vector<ScalingRow>& rows, const std::string& title,
                                 const std::string& png_name);

}  // namespace vdtm
