// Rendering flags shared by the subcommands that render (render, flyaround, eval, bench).
#pragma once

#include <cmath>
#include <cstdio>
#include <map>
#include <string>

#include <CLI/CLI.hpp>

#include "core/error.h"
#include "render/render_options.h"

namespace vdtm::cli {

struct RenderFlags {
  RenderOptions render;
  std::string fitness = "thesis";
  std::string blend = "vdtm";
  bool no_fill = false;
  bool no_mipmaps = false;

  // The options these flags describe; throws InputError when they do not validate.
  RenderOptions Resolve() const {
    static const std::map<std::string, BlendMode> kBlends = {
        {"vdtm", BlendMode::kViewDependent}, {"nearest", BlendMode::kNearestPhoto},
        {"face", BlendMode::kBestPerFace}, {"average", BlendMode::kAverage}};
    RenderOptions options = render;
    options.fitness = fitness == "angle" ? FitnessMetric::kAngle : FitnessMetric::kThesis;
    options.blend = kBlends.at(blend);
    options.fill_holes = !no_fill;
    options.source.mipmaps = !no_mipmaps;
    std::string why;
    if (!options.Validate(&why)) throw InputError("options", why);
    return options;
  }
};

inline void AddRenderFlags(CLI::App* command, RenderFlags* flags) {
  command->add_option("-k", flags->render.k, "Photos blended per pixel")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  command->add_option("--fitness", flags->fitness,
                      "thesis: sin(u_r,u_v)/|cos(u_r,n)| (Debevec 1996 §6.3); angle: the plain angle")
      ->check(CLI::IsMember({"thesis", "angle"}))
      ->capture_default_str();
  command->add_option("--blend", flags->blend,
                      "vdtm (k best, ULR weights), or the baselines nearest (one nearest photo), "
                      "face (one photo per face), average (unweighted)")
      ->check(CLI::IsMember({"vdtm", "nearest", "face", "average"}))
      ->capture_default_str();
  command->add_option("--feather", flags->render.source.feather_fraction,
                      "Feather ramp at borders, masks and silhouettes, as a fraction of the photo "
                      "diagonal")
      ->check(CLI::Range(0.0, 0.5))
      ->capture_default_str();
  command->add_option("--depth-scale", flags->render.source.depth_map_scale,
                      "Depth-map resolution relative to the photo, (0, 1]")
      ->check(CLI::Range(0.01, 1.0))
      ->capture_default_str();
  command->add_option("--depth-bias", flags->render.depth_bias_pixels,
                      "Visibility bias in depth-map pixels (scaled by depth and slope)")
      ->check(CLI::Range(0.0, 100.0))
      ->capture_default_str();
  command->add_flag("--no-fill", flags->no_fill, "Leave holes transparent (no hole filling)");
  command->add_flag("--no-mipmaps", flags->no_mipmaps,
                    "Sample photos bilinearly at full resolution even where they are minified");
}

// "WxH" in pixels; throws InputError naming the flag.
inline void ParseSize(const std::string& text, const char* flag, int* width, int* height) {
  int w = 0, h = 0;
  char tail = 0;
  if (std::sscanf(text.c_str(), "%dx%d%c", &w, &h, &tail) != 2 || w < 1 || h < 1 || w > 32768 ||
      h > 32768) {
    throw InputError(flag, "expected WxH in pixels (e.g. 1280x720), got '" + text + "'");
  }
  *width = w;
  *height = h;
}

}  // namespace vdtm::cli
