// `vdtm proxy PROJECT [-o proxy.ply]`: fit the simplest proxy that explains the sparse points
// (proxy/proxy_fit.h) and write it as a PLY. A mesh the user supplied always wins: without -o
// the proxy goes to PROJECT/proxy.ply only when the project has no mesh yet.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "cli/project_flags.h"
#include "core/error.h"
#include "core/format.h"
#include "importers/image_io.h"
#include "importers/mesh/mesh_io.h"
#include "proxy/proxy_fit.h"
#include "proxy/proxy_overlay.h"

namespace vdtm::cli {
namespace {

struct ProxyCommandOptions {
  ProjectOptions project;
  std::filesystem::path output;
  bool json = false;
  bool no_box = false;
  bool no_ground = false;
  bool ascii = false;
  std::filesystem::path overlay;
  std::string overlay_view;
  ProxyOptions fit;
};

nlohmann::json Vec(const glm::dvec3& v) { return {v.x, v.y, v.z}; }

nlohmann::json PrimitiveJson(const ProxyPrimitive& p) {
  nlohmann::json out = {{"name", p.name},
                        {"kind", PrimitiveKindName(p.kind)},
                        {"points", p.inliers.size()},
                        {"support", p.support},
                        {"rms", p.rms},
                        {"area", p.Area()}};
  if (p.kind == PrimitiveKind::kBox) {
    out["center"] = Vec(p.box.center);
    out["axes"] = {Vec(p.box.axes[0]), Vec(p.box.axes[1]), Vec(p.box.axes[2])};
    out["size"] = Vec(2.0 * p.box.half_size);
  } else {
    out["normal"] = Vec(p.plane.normal);
    out["offset"] = p.plane.offset;
    nlohmann::json corners = nlohmann::json::array();
    for (const glm::dvec3& c : p.rect.Corners()) corners.push_back(Vec(c));
    out["corners"] = corners;
    out["size"] = {2.0 * p.rect.half_size.x, 2.0 * p.rect.half_size.y};
  }
  return out;
}

std::string PrimitiveSize(const ProxyPrimitive& p) {
  if (p.kind == PrimitiveKind::kBox) {
    return Format("%.4g x %.4g x %.4g", 2 * p.box.half_size.x, 2 * p.box.half_size.y,
                  2 * p.box.half_size.z);
  }
  return Format("%.4g x %.4g", 2 * p.rect.half_size.x, 2 * p.rect.half_size.y);
}

// The photograph --overlay draws on (--overlay-view, else the model's first), checked before
// fitting so that a bad photograph never leaves a proxy written and an error; null without
// --overlay.
const Image* CheckedOverlayImage(const ProxyCommandOptions& options, const Project& project) {
  if (options.overlay.empty()) return nullptr;
  if (project.model.images.empty()) throw InputError(project.paths.sparse_dir.string(), "no registered images to overlay");
  const Image* overlay_image = options.overlay_view.empty() ? &project.model.images.front()
                                                            : project.model.FindImageByName(options.overlay_view);
  if (overlay_image == nullptr) {
    throw InputError(project.paths.sparse_dir.string(), "no image named '" + options.overlay_view + "' in this model");
  }
  const ImageHeader header = ReadImageHeader(project.ImagePath(*overlay_image));
  const Camera& camera = project.model.CameraOf(*overlay_image);
  if (header.width != static_cast<int>(camera.width) || header.height != static_cast<int>(camera.height)) {
    throw InputError(project.ImagePath(*overlay_image).string(), "photograph size differs from its camera's");
  }
  return overlay_image;
}

// The fit's report: the points it read (`total_weight` their weights), the fit, where it wrote.
void PrintFitJson(const ProxyCommandOptions& options, const ProxyInput& input, const ProxyFit& fit,
                  double total_weight, const std::filesystem::path& output, const Image* overlay_image) {
  const ProxyScale& s = fit.scale;
  nlohmann::json out;
  out["points"] = {{"count", input.points.size()}, {"total_weight", total_weight}};
  out["scale"] = {{"size", s.size}, {"extent", Vec(s.extent)}, {"spacing", s.spacing},
                  {"noise", s.noise}, {"camera_up_agreement", s.camera_up_agreement}};
  out["up"] = {{"direction", Vec(fit.up)}, {"source", fit.up_source}};
  out["sigma"] = fit.sigma;
  out["threshold"] = fit.threshold;
  for (const ProxyPrimitive& c : fit.candidates) out["candidates"].push_back(PrimitiveJson(c));
  for (size_t k = 0; k < fit.models.size(); ++k) {
    const ModelScore& m = fit.models[k];
    std::vector<std::string> names;
    for (int j : m.members) names.push_back(fit.candidates[j].name);
    out["models"].push_back({{"family", m.family},
                             {"primitives", names},
                             {"parameters", m.parameters},
                             {"neg2_log_likelihood", m.neg2_log_likelihood},
                             {"penalty", m.penalty},
                             {"bic", m.bic},
                             {"background_share", m.background_share},
                             {"winner", static_cast<int>(k) == fit.winner}});
  }
  out["winner"] = fit.winner >= 0 ? nlohmann::json(ModelLabel(fit.models[fit.winner], fit.candidates)) : nullptr;
  out["planes"] = 0;
  for (const ProxyPrimitive& p : fit.primitives) {
    out["primitives"].push_back(PrimitiveJson(p));
    out["planes"] = out["planes"].get<int>() + (p.kind == PrimitiveKind::kBox ? 6 : 1);
  }
  out["reason"] = fit.reason;
  out["refusals"] = fit.refusals;
  out["warnings"] = fit.warnings;
  out["output"] = fit.winner >= 0 ? nlohmann::json(output.string()) : nullptr;
  out["mesh"] = {{"vertices", fit.mesh.vertices.size()}, {"triangles", fit.mesh.faces.size()}};
  out["seconds"] = fit.seconds;
  for (const auto& [stage, seconds] : fit.stage_seconds) out["stage_seconds"][stage] = seconds;
  out["overlay"] = overlay_image && fit.winner >= 0 ? nlohmann::json(options.overlay.string()) : nullptr;
  std::cout << out.dump(2) << "\n";
}

void PrintFitText(const ProxyCommandOptions& options, const ProxyOptions& fit_options,
                  const ProxyInput& input, const ProxyFit& fit, double total_weight,
                  const std::filesystem::path& output, const Image* overlay_image) {
  const ProxyScale& s = fit.scale;
  std::printf("points      %zu (total weight %.1f from track lengths and reprojection errors)\n",
              input.points.size(), total_weight);
  std::printf("scale       size %.4g, spacing %.3g, local noise %.3g (all from the points)\n", s.size,
              s.spacing, s.noise);
  std::printf("up          [%.4f %.4f %.4f] from the %s (cameras' up agreement %.2f)\n", fit.up.x, fit.up.y,
              fit.up.z, fit.up_source.c_str(), s.camera_up_agreement);
  std::printf("tolerance   sigma %.4g = max(noise, detail %.3g x size), RANSAC threshold %.4g\n", fit.sigma,
              fit_options.detail, fit.threshold);
  std::printf("candidates  %zu\n", fit.candidates.size());
  std::printf("  %-10s %-6s %7s %9s %9s  %s\n", "name", "kind", "points", "support", "rms", "size / normal");
  for (const ProxyPrimitive& c : fit.candidates) {
    std::printf("  %-10s %-6s %7zu %9.1f %9.3g  %s", c.name.c_str(), PrimitiveKindName(c.kind), c.inliers.size(),
                c.support, c.rms, PrimitiveSize(c).c_str());
    if (c.kind != PrimitiveKind::kBox)
      std::printf("  n [%.3f %.3f %.3f]", c.plane.normal.x, c.plane.normal.y, c.plane.normal.z);
    std::printf("\n");
  }
  std::printf("models      BIC = -2 ln L + k ln n (n = %.1f); lower is better\n", total_weight);
  std::printf("  %-7s %4s %12s %10s %12s %9s  %s\n", "family", "k", "-2 ln L", "k ln n", "BIC", "dBIC", "primitives");
  const double best = fit.winner >= 0 ? fit.models[fit.winner].bic : 0.0;
  for (size_t k = 0; k < fit.models.size(); ++k) {
    const ModelScore& m = fit.models[k];
    std::printf("%s %-7s %4d %12.1f %10.1f %12.1f %+9.1f  %s\n", static_cast<int>(k) == fit.winner ? "*" : " ",
                m.family.c_str(), m.parameters, m.neg2_log_likelihood, m.penalty, m.bic, m.bic - best,
                ModelLabel(m, fit.candidates).c_str());
  }
  std::printf("winner      %s\n", fit.reason.c_str());
  for (const std::string& r : fit.refusals) std::printf("refused     %s\n", r.c_str());
  for (const std::string& w : fit.warnings) std::printf("warning     %s\n", w.c_str());
  if (fit.winner >= 0) {
    std::printf("wrote       %s: %zu vertices, %zu triangles (%.2f s:", output.string().c_str(),
                fit.mesh.vertices.size(), fit.mesh.faces.size(), fit.seconds);
    for (const auto& [stage, seconds] : fit.stage_seconds) std::printf(" %s %.3f", stage.c_str(), seconds);
    std::printf(")\n");
    if (overlay_image != nullptr)
      std::printf("overlay     %s over %s\n", options.overlay.string().c_str(), overlay_image->name.c_str());
  }
}

int RunProxy(const ProxyCommandOptions& options) {
  ProxyOptions fit_options = options.fit;
  fit_options.allow_box = !options.no_box;
  fit_options.allow_ground = !options.no_ground;
  std::string why;
  if (!fit_options.Validate(&why)) throw InputError("options", why);

  const Project project = LoadProject(options.project);
  std::filesystem::path output = options.output;
  if (output.empty()) {
    if (!project.paths.mesh_path.empty()) {
      throw InputError(project.paths.mesh_path.string(),
                       "the project already has a proxy mesh, and a supplied mesh always wins; "
                       "give -o PATH to write the fitted proxy elsewhere (or to replace this one)");
    }
    output = options.project.project_dir / "proxy.ply";
  }
  // proxy fits a new mesh from the points: replacing the project's mesh is its job.
  ProjectPaths inputs = project.paths;
  inputs.mesh_path.clear();
  OutputPolicy outputs = ProjectInputs(inputs);
  outputs.CheckFile(output, "-o");
  if (!options.overlay.empty()) outputs.CheckFile(options.overlay, "--overlay");
  const Image* overlay_image = CheckedOverlayImage(options, project);
  ProxyInput input = ProxyInputFromReconstruction(project.model);
  input.source = project.paths.sparse_dir.string();
  if (input.points.size() < 10) {
    throw InputError(project.paths.sparse_dir.string(),
                     "only " + std::to_string(input.points.size()) +
                         " usable 3D points (track length >= 2): too few to fit a proxy");
  }
  const ProxyFit fit = FitProxy(input, fit_options);
  if (fit.winner >= 0) {
    WritePly(output, fit.mesh, options.ascii ? PlyEncoding::kAscii : PlyEncoding::kBinaryLittleEndian);
    if (overlay_image != nullptr) {
      const FloatImage photo = ReadImageLinear(project.ImagePath(*overlay_image));
      WriteImageLinear(options.overlay, OverlayProxy(photo, project.model.CameraOf(*overlay_image),
                                                     overlay_image->cam_from_world, fit.primitives));
    }
  }

  double total_weight = 0.0;
  for (const ProxyPoint& p : input.points) total_weight += p.weight;
  if (options.json) {
    PrintFitJson(options, input, fit, total_weight, output, overlay_image);
  } else {
    PrintFitText(options, fit_options, input, fit, total_weight, output, overlay_image);
  }
  if (fit.winner < 0) {
    std::fprintf(stderr, "vdtm: error: %s: nothing written\n", fit.reason.c_str());
    return 1;
  }
  return 0;
}

}  // namespace

void RegisterProxy(CLI::App& app, Runner* runner) {
  auto options = std::make_shared<ProxyCommandOptions>();
  CLI::App* command = app.add_subcommand(
      "proxy", "Fit a proxy (planes, a box, the ground) to the sparse points, choosing how many primitives "
               "by BIC; writes PROJECT/proxy.ply unless the project has a mesh (then -o is required)");
  AddProjectFlags(command, &options->project);
  command->add_option("-o,--output", options->output,
                      "Where to write the proxy PLY (default PROJECT/proxy.ply when the project has no mesh)");
  command->add_flag("--json", options->json, "Print the report as JSON");
  command->add_option("--detail", options->fit.detail,
                      "Modelling tolerance as a fraction of the scene size: shallower relief is left to the "
                      "texturing")
      ->capture_default_str();
  command->add_option("--max-planes", options->fit.max_planes, "Candidate planes proposed by RANSAC")
      ->capture_default_str();
  command->add_option("--min-support", options->fit.min_support,
                      "Smallest candidate plane, as a fraction of the total point weight")
      ->capture_default_str();
  command->add_option("--cell-size", options->fit.cell_size,
                      "Mesh triangle legs as a fraction of the scene size")
      ->capture_default_str();
  command->add_option("--ground-margin", options->fit.ground_margin,
                      "Ground beyond the cameras and the building, fraction of the scene size")
      ->capture_default_str();
  command->add_option("--seed", options->fit.seed, "Seed of the random sampling")->capture_default_str();
  command->add_flag("--no-box", options->no_box, "Do not try an oriented box");
  command->add_flag("--no-ground", options->no_ground, "Do not look for a ground plane");
  command->add_flag("--ascii", options->ascii, "Write an ASCII PLY instead of binary");
  command->add_option("--overlay", options->overlay,
                      "Also write a picture of the proxy over a photograph (PNG/JPEG by extension)");
  command->add_option("--overlay-view", options->overlay_view,
                      "The photograph for --overlay, by image name (default: the model's first image)");
  command->callback([runner, options] { *runner = [options] { return RunProxy(*options); }; });
}

}  // namespace vdtm::cli
