// `vdtm proxy` on the real capture (Lund door: a Romanesque portal in a stone wall, 11k points):
// a proxy is fitted and reported, the output rules protect a user's mesh, and, where the binary
// has `render`, leave-one-out renders of held-out photographs on the fitted proxy are scored
// (PSNR over the pixels the proxy covers, and that coverage).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "importers/colmap/colmap_io.h"
#include "importers/image_io.h"
#include "importers/mesh/mesh_io.h"
#include "test_util.h"

namespace vdtm {
namespace {

namespace fs = std::filesystem;
using test_util::Quote;
using test_util::RunCommand;
using test_util::Vdtm;

// A project folder that borrows the dataset's photos and model (no mesh of its own).
fs::path MakeProject(const test_util::TempDir& dir) {
  const fs::path dataset = test_util::SharedDataset("lund_door");
  const fs::path project = dir.path() / "project";
  fs::create_directories(project);
  fs::create_directory_symlink(fs::absolute(dataset / "images"), project / "images");
  fs::create_directory_symlink(fs::absolute(dataset / "sparse"), project / "sparse");
  return project;
}

TEST(ProxyCommand, LundDoorFitsAProxyAndReportsIt) {
  if (!fs::exists(test_util::SharedDataset("lund_door"))) GTEST_SKIP() << "dataset missing";
  const test_util::TempDir dir("proxy_lund");
  const fs::path project = MakeProject(dir);
  const auto run = RunCommand(Vdtm() + " proxy --json " + Quote(project) + " --overlay " +
                              Quote(dir.path() / "overlay.png") + " --overlay-view DSC_0006.JPG");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const auto report = nlohmann::json::parse(run.out);
  const int planes = report["planes"].get<int>();
  std::printf("lund_door: %d planes, winner %s\n  %s\n  %.2f s\n", planes,
              report["winner"].get<std::string>().c_str(), report["reason"].get<std::string>().c_str(),
              report["seconds"].get<double>());
  EXPECT_GE(planes, 3);  // the wall, the splayed jambs: one plane does not explain a portal
  EXPECT_EQ(report["points"]["count"], 11384);
  EXPECT_EQ(report["up"]["source"], "cameras");
  // The winner is the model with the lowest score.
  double best = 1e300, winner = 0.0;
  for (const auto& model : report["models"]) {
    best = std::min(best, model["bic"].get<double>());
    if (model["winner"].get<bool>()) winner = model["bic"].get<double>();
  }
  EXPECT_EQ(winner, best);
  // The default output, a readable mesh of sensible size inside the points' neighbourhood.
  const fs::path ply = project / "proxy.ply";
  ASSERT_TRUE(fs::exists(ply));
  EXPECT_EQ(report["output"], ply.string());
  MeshReadReport read;
  const TriangleMesh mesh = ReadMesh(ply, &read);
  EXPECT_EQ(mesh.faces.size(), report["mesh"]["triangles"].get<size_t>());
  EXPECT_EQ(read.degenerate_dropped, 0u);
  const BoundingBox box = ComputeBoundingBox(mesh);
  EXPECT_LT(box.Diagonal(), 3.0 * report["scale"]["size"].get<double>());
  EXPECT_TRUE(fs::exists(dir.path() / "overlay.png"));
  // Every triangle's front faces at least one camera (its normal agrees with the cameras that saw
  // its plane); checked against the camera centres of the model through `vdtm info`.
  const auto info = RunCommand(Vdtm() + " info --json " + Quote(project));
  ASSERT_EQ(info.exit_code, 0) << info.err;
  const auto photos = nlohmann::json::parse(info.out)["photos"];
  size_t facing = 0;
  for (const auto& f : mesh.faces) {
    const glm::dvec3 a = mesh.vertices[f[0]], b = mesh.vertices[f[1]], c = mesh.vertices[f[2]];
    const glm::dvec3 n = glm::cross(b - a, c - a), center = (a + b + c) / 3.0;
    bool seen = false;
    for (const auto& photo : photos) {
      const glm::dvec3 eye(photo["centre"][0].get<double>(), photo["centre"][1].get<double>(),
                           photo["centre"][2].get<double>());
      seen |= glm::dot(n, eye - center) > 0.0;
    }
    facing += seen;
  }
  EXPECT_EQ(facing, mesh.faces.size());
}

TEST(ProxyCommand, NeverOverwritesAMeshUnlessTold) {
  if (!fs::exists(test_util::SharedDataset("lund_door"))) GTEST_SKIP() << "dataset missing";
  const test_util::TempDir dir("proxy_rules");
  const fs::path project = MakeProject(dir);
  const fs::path user_mesh = project / "proxy.obj";
  {
    std::ofstream out(user_mesh);
    out << "v 0 0 20\nv 1 0 20\nv 0 1 20\nf 1 2 3\n";
  }
  const std::string before = test_util::ReadText(user_mesh);
  // The project has a mesh: without -o nothing is written.
  const auto refused = RunCommand(Vdtm() + " proxy " + Quote(project));
  EXPECT_EQ(refused.exit_code, 1);
  EXPECT_NE(refused.err.find("give -o"), std::string::npos) << refused.err;
  EXPECT_FALSE(fs::exists(project / "proxy.ply"));
  EXPECT_EQ(test_util::ReadText(user_mesh), before);
  // -o elsewhere: written there; the user's mesh untouched.
  const fs::path elsewhere = dir.path() / "fitted.ply";
  const auto written = RunCommand(Vdtm() + " proxy " + Quote(project) + " -o " + Quote(elsewhere));
  ASSERT_EQ(written.exit_code, 0) << written.err;
  EXPECT_TRUE(fs::exists(elsewhere));
  EXPECT_EQ(test_util::ReadText(user_mesh), before);
  // Bad options are refused before anything is read or written.
  const auto bad = RunCommand(Vdtm() + " proxy " + Quote(project) + " --detail 0 -o " + Quote(dir.path() / "x.ply"));
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("detail"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(dir.path() / "x.ply"));
}

// The planes of a mesh: triangles grouped by (normal, offset), with their area and centroid.
struct MeshPlane {
  glm::dvec3 normal{0.0};
  double offset = 0.0;
  double area = 0.0;
  glm::dvec3 centroid{0.0};
  BoundingBox box;
};
std::vector<MeshPlane> MeshPlanes(const TriangleMesh& mesh, double offset_tolerance) {
  std::vector<MeshPlane> planes;
  for (const auto& f : mesh.faces) {
    const glm::dvec3 a = mesh.vertices[f[0]], b = mesh.vertices[f[1]], c = mesh.vertices[f[2]];
    const glm::dvec3 cross = glm::cross(b - a, c - a);
    const double area = 0.5 * glm::length(cross);
    if (area <= 0.0) continue;
    const glm::dvec3 n = cross / (2.0 * area);
    const double offset = glm::dot(n, a);
    MeshPlane* found = nullptr;
    for (MeshPlane& p : planes)
      if (glm::dot(p.normal, n) > std::cos(0.5 * 3.14159265 / 180) && std::abs(p.offset - offset) < offset_tolerance) found = &p;
    if (!found) {
      planes.push_back({n, offset, 0.0, glm::dvec3(0.0), {}});
      found = &planes.back();
    }
    found->centroid = (found->centroid * found->area + area * (a + b + c) / 3.0) / (found->area + area);
    found->area += area;
    for (const glm::dvec3& v : {a, b, c}) found->box.Extend(v);
  }
  return planes;
}

TEST(ProxyCommand, SyntheticCaptureFacesWithinTwoPercentAndTwoDegrees) {
  // sample_project: the synthetic building (recessed windows, pilasters, cornices, a tree) whose
  // sparse points lie on the detailed geometry; its own proxy.ply holds the true blocks.
  const fs::path sample = fs::path(VDTM_SOURCE_DIR) / "sample_project";
  if (!fs::exists(sample / "proxy.ply")) GTEST_SKIP() << "no sample_project";
  const test_util::TempDir dir("proxy_synth");
  const fs::path fitted_path = dir.path() / "fitted.ply";
  const auto run = RunCommand(Vdtm() + " proxy --json " + Quote(sample) + " -o " + Quote(fitted_path));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const auto report = nlohmann::json::parse(run.out);
  std::printf("sample_project: %d planes; %s\n", report["planes"].get<int>(), report["reason"].get<std::string>().c_str());
  constexpr double kSceneSize = 18.6;  // the building's horizontal diagonal (sample_project/README.md)
  const std::vector<MeshPlane> truth = MeshPlanes(ReadMesh(sample / "proxy.ply"), 1e-3 * kSceneSize);
  const std::vector<MeshPlane> fitted = MeshPlanes(ReadMesh(fitted_path), 1e-3 * kSceneSize);
  const Reconstruction model = ReadReconstruction(sample / "sparse" / "0");
  int compared = 0;
  for (const MeshPlane& t : truth) {
    // The faces the photographs saw: at least 20 sparse points inside them, away from their edges
    // (not the bottoms, not the annex face inside the main block, not the main roof, which the
    // cameras only graze: its few points are on the cornice along its edges).
    int on_face = 0;
    glm::dvec3 margin = 0.15 * (t.box.max - t.box.min);
    for (int k = 0; k < 3; ++k)
      if (t.box.max[k] - t.box.min[k] < 0.01 * kSceneSize) margin[k] = -0.1;  // the face's thin axis
    for (const Point3D& p : model.points3D) {
      const bool inside = glm::all(glm::greaterThanEqual(p.xyz, t.box.min + margin)) &&
                          glm::all(glm::lessThanEqual(p.xyz, t.box.max - margin));
      on_face += inside && std::abs(glm::dot(t.normal, p.xyz) - t.offset) < 0.01 * kSceneSize;
    }
    if (on_face < 20) continue;
    ++compared;
    double best_angle = 180.0, best_offset = 1e300;
    for (const MeshPlane& f : fitted) {
      const double angle = std::acos(std::clamp(glm::dot(f.normal, t.normal), -1.0, 1.0)) * 180.0 / 3.14159265358979;
      if (angle > 10.0) continue;
      const double offset = std::abs(glm::dot(f.normal, t.centroid) - f.offset);
      if (offset < best_offset) best_offset = offset, best_angle = angle;
    }
    std::printf("  true face n [%.2f %.2f %.2f] d %.2f (%d points): normal %.2f deg, offset %.2f%% of the size\n",
                t.normal.x, t.normal.y, t.normal.z, t.offset, on_face, best_angle, 100.0 * best_offset / kSceneSize);
    EXPECT_LT(best_angle, 2.0);
    EXPECT_LT(best_offset, 0.02 * kSceneSize);
  }
  EXPECT_GE(compared, 8);  // ground, four main walls (one behind the annex), three annex walls, annex roof
  // Nothing for the window and door recesses: at most one plane per true face seen.
  EXPECT_LE(report["planes"].get<int>(), compared + 1);
}

// 8-bit RGBA of a PNG, through OpenImageIO.
bool ReadRgba8(const fs::path& path, int* width, int* height, std::vector<unsigned char>* pixels) {
  auto in = OIIO::ImageInput::open(path.string());
  if (!in) return false;
  const OIIO::ImageSpec& spec = in->spec();
  if (spec.nchannels != 4) return false;
  *width = spec.width;
  *height = spec.height;
  pixels->resize(static_cast<size_t>(spec.width) * spec.height * 4);
  return in->read_image(0, 0, 0, 4, OIIO::TypeDesc::UINT8, pixels->data());
}

double EncodeSrgb(double linear) {
  linear = std::clamp(linear, 0.0, 1.0);
  return linear <= 0.0031308 ? 12.92 * linear : 1.055 * std::pow(linear, 1.0 / 2.4) - 0.055;
}

TEST(ProxyCommand, LundDoorLeaveOneOutOnTheFittedProxy) {
  if (!fs::exists(test_util::SharedDataset("lund_door"))) GTEST_SKIP() << "dataset missing";
  const auto help = RunCommand(Vdtm() + " --help");
  if (help.out.find("render") == std::string::npos) GTEST_SKIP() << "this vdtm has no render";
  const test_util::TempDir dir("proxy_loo");
  const fs::path project = MakeProject(dir);
  ASSERT_EQ(RunCommand(Vdtm() + " proxy " + Quote(project)).exit_code, 0);
  // A quarter of the photographs' resolution (the photograph box-filtered to match), three held
  // out photographs across the arc of cameras.
  constexpr int kFactor = 4;
  double worst_psnr = 1e9, worst_coverage = 1.0;
  for (const char* view : {"DSC_0002.JPG", "DSC_0006.JPG", "DSC_0011.JPG"}) {
    const fs::path out = dir.path() / (std::string(view) + ".png");
    const auto render = RunCommand(Vdtm() + " render " + Quote(project) + " --view " + view +
                                   " --leave-out --scale 0.25 -o " + Quote(out));
    ASSERT_EQ(render.exit_code, 0) << render.err;
    int width = 0, height = 0;
    std::vector<unsigned char> rendered;
    ASSERT_TRUE(ReadRgba8(out, &width, &height, &rendered));
    const FloatImage photo = ReadImageLinear(test_util::SharedDataset("lund_door") / "images" / view);
    ASSERT_EQ(photo.width, width * kFactor);
    ASSERT_EQ(photo.height, height * kFactor);
    double squared = 0.0;
    size_t covered = 0;
    for (int y = 0; y < height; ++y) {
      for (int x = 0; x < width; ++x) {
        const unsigned char* p = &rendered[(static_cast<size_t>(y) * width + x) * 4];
        if (p[3] < 255) continue;  // the proxy does not cover this pixel (or only partly)
        ++covered;
        for (int c = 0; c < 3; ++c) {
          double sum = 0.0;
          for (int dy = 0; dy < kFactor; ++dy)
            for (int dx = 0; dx < kFactor; ++dx) sum += photo.at(x * kFactor + dx, y * kFactor + dy, c);
          const double truth = 255.0 * EncodeSrgb(sum / (kFactor * kFactor));
          squared += (p[c] - truth) * (p[c] - truth);
        }
      }
    }
    ASSERT_GT(covered, 0u);
    const double psnr = 10.0 * std::log10(255.0 * 255.0 / (squared / (3.0 * covered)));
    const double coverage = static_cast<double>(covered) / (static_cast<double>(width) * height);
    std::printf("leave-one-out %s: PSNR %.2f dB over %.1f%% of the frame\n", view, psnr, 100.0 * coverage);
    worst_psnr = std::min(worst_psnr, psnr);
    worst_coverage = std::min(worst_coverage, coverage);
  }
  EXPECT_GE(worst_psnr, 20.0);
  EXPECT_GE(worst_coverage, 0.7);
}

}  // namespace
}  // namespace vdtm
