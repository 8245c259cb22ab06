// Rendering flags shared by the subcommands that render (render, flyaround, eval, bench).
#pragma once

#include <cmath>
#include <cstdio>
#include <map>
#include <string>

#include <CLI/CLI.hpp>

#include "core/error.h"
#include "render/environment.h"
#include "render/render_options.h"

namespace vdtm::cli {

struct RenderFlags {
  RenderOptions render;
  std::string fitness = "thesis";
  std::string blend = "vdtm";
  bool no_fill = false;
  bool no_mipmaps = false;
  std::string weights = "pixel";
  std::string preselect = "auto";
  std::string exposure = "on";
  std::string source_precision = "auto";
  // What lies behind the proxy (environment.h); the command sets its default before AddRenderFlags.
  std::string background = "transparent";

  Background ResolveBackground() const {
    Background b;
    std::string why;
    if (!ParseBackground(background, &b, &why)) throw InputError("--background", why);
    return b;
  }

  // The options these flags describe; throws InputError (naming the flag where one is at fault)
  // when they do not validate.
  RenderOptions Resolve() const {
    static const std::map<std::string, BlendMode> kBlends = {
        {"vdtm", BlendMode::kViewDependent}, {"nearest", BlendMode::kNearestPhoto},
        {"face", BlendMode::kBestPerFace}, {"average", BlendMode::kAverage}};
    static const std::map<std::string, WeightMode> kWeights = {
        {"pixel", WeightMode::kPixel}, {"vertex", WeightMode::kVertex},
        {"face", WeightMode::kFace}, {"subdivided", WeightMode::kSubdivided}};
    RenderOptions options = render;
    options.fitness = fitness == "angle" ? FitnessMetric::kAngle : FitnessMetric::kThesis;
    options.blend = kBlends.at(blend);
    options.fill_holes = !no_fill;
    if (exposure != "on" && exposure != "off") {
      throw InputError("--exposure", "expected on or off, got '" + exposure + "'");
    }
    options.exposure = exposure == "on";
    options.source.mipmaps = !no_mipmaps;
    if (source_precision == "auto") {
      options.source.precision = SourceViewOptions::Precision::kAuto;
    } else if (source_precision == "8") {
      options.source.precision = SourceViewOptions::Precision::k8;
    } else if (source_precision == "16") {
      options.source.precision = SourceViewOptions::Precision::k16;
    } else {
      throw InputError("--source-precision", "expected auto, 8 or 16, got '" + source_precision + "'");
    }
    options.environment = ResolveBackground().kind == Background::Kind::kEnvironment;
    const auto weight_mode = kWeights.find(weights);
    if (weight_mode == kWeights.end()) {
      throw InputError("--weights", "expected pixel, vertex, face or subdivided, got '" + weights + "'");
    }
    options.weights = weight_mode->second;
    if (options.subdivide < 1 || options.subdivide > 32) {
      throw InputError("--subdivide", "expected 1..32 subdivisions per face edge, got " +
                                          std::to_string(options.subdivide));
    }
    if (preselect == "auto") {
      options.preselect = kPreselectAuto;
    } else {
      int cap = -1;
      char tail = 0;
      if (std::sscanf(preselect.c_str(), "%d%c", &cap, &tail) != 1 || cap < 0) {
        throw InputError("--preselect", "expected auto, 0 (off) or a cap >= 1, got '" + preselect + "'");
      }
      options.preselect = cap;
    }
    if (options.supersample < 1 || options.supersample > 4) {
      throw InputError("--supersample", "expected 1..4 subsamples per pixel and axis, got " +
                                            std::to_string(options.supersample));
    }
    std::string why;
    if (!options.Validate(&why)) throw InputError("options", why);
    return options;
  }
};

// The flags of the blend itself (-k, --fitness, --feather, --depth-bias), which the web viewer
// (export-web) shares.
inline void AddBlendFlags(CLI::App* command, RenderFlags* flags) {
  command->add_option("-k", flags->render.k, "Photos blended per pixel")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  command->add_option("--fitness", flags->fitness,
                      "thesis: sin(u_r,u_v)/|cos(u_r,n)| (Debevec 1996 §6.3); angle: the plain angle")
      ->check(CLI::IsMember({"thesis", "angle"}))
      ->capture_default_str();
  command->add_option("--feather", flags->render.source.feather_fraction,
                      "Feather ramp at borders, masks and silhouettes, as a fraction of the photo "
                      "diagonal")
      ->check(CLI::Range(0.0, 0.5))
      ->capture_default_str();
  command->add_option("--depth-bias", flags->render.depth_bias_pixels,
                      "Visibility bias in depth-map pixels (scaled by depth and slope)")
      ->check(CLI::Range(0.0, 100.0))
      ->capture_default_str();
}

inline void AddRenderFlags(CLI::App* command, RenderFlags* flags) {
  AddBlendFlags(command, flags);
  command->add_option("--blend", flags->blend,
                      "vdtm (k best, ULR weights), or the baselines nearest (one nearest photo), "
                      "face (one photo per face), average (unweighted)")
      ->check(CLI::IsMember({"vdtm", "nearest", "face", "average"}))
      ->capture_default_str();
  command->add_option("--depth-scale", flags->render.source.depth_map_scale,
                      "Depth-map resolution relative to the photo, (0, 1]")
      ->check(CLI::Range(0.01, 1.0))
      ->capture_default_str();
  command->add_flag("--no-fill", flags->no_fill, "Leave holes transparent (no hole filling)");
  command->add_option("--fill-limit", flags->render.fill_limit,
                      "Fill only holes no deeper than this fraction of the frame diagonal (pixels "
                      "to the nearest photographed pixel); deeper ones stay transparent; 1 fills all")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  command->add_flag("--no-mipmaps", flags->no_mipmaps,
                    "Sample photos bilinearly at full resolution even where they are minified");
  command->add_option("--source-precision", flags->source_precision,
                      "How photos are kept for rendering: auto (8-bit sRGB for 8-bit photos, half "
                      "floats for 16-bit and float ones: EXR, 16-bit PNG/TIFF), 8 (always 8-bit: "
                      "half the memory), 16 (always half floats)")
      ->capture_default_str();
  command->add_option("--weights", flags->weights,
                      "Where the view-dependent weights are evaluated: pixel (exact), vertex (face "
                      "corners, interpolated), face (one set per face), subdivided (an N x N "
                      "subdivision of each face, interpolated); thesis §6.7")
      ->capture_default_str();
  command->add_option("--subdivide", flags->render.subdivide,
                      "N for --weights subdivided: evaluation points per face edge, 1..32")
      ->capture_default_str();
  command->add_option("--preselect", flags->preselect,
                      "Candidate photos kept per frame, chosen by frustum overlap and viewing "
                      "direction on a sparse sample of the seen surface: a cap N, 0 = all, "
                      "auto = max(4(k+1), 16)")
      ->capture_default_str();
  command->add_option("--background", flags->background,
                      "Behind the proxy: environment (the photos projected onto a background at "
                      "infinity, blended view-dependently: sky, far scenery), black, transparent "
                      "(alpha; videos are black there) or #RRGGBB; alpha and --layers still tell "
                      "what the proxy covered")
      ->capture_default_str();
  command->add_option("--supersample", flags->render.supersample,
                      "Render s x s subsamples per output pixel and box-filter them (alpha-aware), "
                      "1..4")
      ->capture_default_str();
  command->add_option("--exposure", flags->exposure,
                      "Exposure compensation: on = a gain per photo and channel, estimated from "
                      "what overlapping photos see of the proxy (geometric mean 1), divided out "
                      "of every sample; off = the photos as they are")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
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
