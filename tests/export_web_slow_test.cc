// `vdtm export-web` end to end: the exported sample_project opened from disk in Debian's
// headless Chromium (SwiftShader's WebGL2), its screenshots against `vdtm render` of the same
// views and against the photographs.
#include <cmath>
#include <cstdio>
#include <regex>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/image.h"
#include "eval/metrics.h"
#include "importers/colmap/colmap_io.h"
#include "importers/image_io.h"
#include "test_util.h"

namespace vdtm {
namespace {

using test_util::Quote;
using test_util::RunCommand;
using test_util::TempDir;
using test_util::Vdtm;

const std::filesystem::path kSample = std::filesystem::path(VDTM_SOURCE_DIR) / "sample_project";
// The colour of surface pixels no photo sees and of the background (hole= in the fragment).
constexpr uint8_t kKey[3] = {255, 0, 255};

bool HaveChromium() { return std::system("command -v chromium >/dev/null 2>&1") == 0; }

// The viewer's URL fragment for a COLMAP image's view: centre (world), cam_from_world
// quaternion, vertical field of view, the canvas at the camera's size.
std::string FragmentOf(const Reconstruction& model, const std::string& name) {
  const Image* image = model.FindImageByName(name);
  EXPECT_NE(image, nullptr) << name;
  if (image == nullptr) return "";
  const Camera& camera = model.CameraOf(*image);
  EXPECT_TRUE(camera.model == CameraModelId::kPinhole || camera.model == CameraModelId::kSimplePinhole);
  const double fy = camera.params[camera.model == CameraModelId::kPinhole ? 1 : 0];
  const glm::dvec3 c = image->CenterInWorld();
  const glm::dquat& q = image->cam_from_world.rotation;
  const double fov = 2.0 * std::atan(0.5 * camera.height / fy) * 180.0 / M_PI;
  char text[512];
  std::snprintf(text, sizeof text,
                "pos=%.17g,%.17g,%.17g&q=%.17g,%.17g,%.17g,%.17g&fov=%.17g&size=%llux%llu&ui=0&hole=%d,%d,%d",
                c.x, c.y, c.z, q.w, q.x, q.y, q.z, fov,
                static_cast<unsigned long long>(camera.width), static_cast<unsigned long long>(camera.height),
                kKey[0], kKey[1], kKey[2]);
  return text;
}

test_util::CommandResult Chromium(const std::filesystem::path& profile, int width, int height,
                                  const std::string& action, const std::string& url) {
  return RunCommand("timeout 100 chromium --headless=new --use-angle=swiftshader "
                    "--enable-unsafe-swiftshader --allow-file-access-from-files --no-sandbox "
                    "--no-first-run --hide-scrollbars --enable-logging=stderr --v=0 --user-data-dir=" +
                    Quote(profile) + " --window-size=" + std::to_string(width) + "," +
                    std::to_string(height) + " " + action + " " + Quote(url));
}

// The page's console messages (Chromium logs each as "CONSOLE", console.error and uncaught
// exceptions alike, at INFO level): the viewer writes none, so every one is a failure.
std::string ConsoleMessages(const std::string& log) {
  std::string messages;
  std::istringstream lines(log);
  for (std::string line; std::getline(lines, line);) {
    if (line.find(":CONSOLE") != std::string::npos) messages += line + "\n";
  }
  return messages;
}

struct Shot {
  FloatImage linear;
  FloatImage covered;  // 1 where the viewer drew a blended colour
  double coverage = 0.0;
};

Shot Screenshot(const std::filesystem::path& site, const std::filesystem::path& profile,
                const std::filesystem::path& png, const std::string& fragment, int width, int height) {
  const auto run = Chromium(profile, width, height, "--screenshot=" + Quote(png),
                            "file://" + (site / "index.html").string() + "#" + fragment);
  EXPECT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(ConsoleMessages(run.err), "");
  Shot shot;
  const Image8 codes = ReadImageSrgb8(png);
  EXPECT_EQ(codes.width, width);
  EXPECT_EQ(codes.height, height);
  shot.linear = ReadImageLinear(png);
  shot.covered = FloatImage(codes.width, codes.height, 1);
  size_t covered = 0;
  for (size_t i = 0; i < static_cast<size_t>(codes.width) * codes.height; ++i) {
    const uint8_t* p = &codes.data[3 * i];
    const bool key = p[0] == kKey[0] && p[1] == kKey[1] && p[2] == kKey[2];
    shot.covered.data[i] = key ? 0.0f : 1.0f;
    covered += !key;
  }
  shot.coverage = static_cast<double>(covered) / (static_cast<double>(width) * height);
  return shot;
}

TEST(ExportWeb, BrowserMatchesRenderAndPhotos) {
  if (!HaveChromium()) GTEST_SKIP() << "chromium is not installed (cmake/setup.sh installs it)";
  TempDir tmp("export_web");
  const std::filesystem::path site = tmp.path() / "site", profile = tmp.path() / "profile";

  const auto exported = RunCommand(Vdtm() + " export-web " + Quote(kSample) + " " + Quote(site));
  ASSERT_EQ(exported.exit_code, 0) << exported.err;
  std::printf("%s", exported.out.c_str());
  for (const char* file : {"index.html", "viewer.js", "blend.frag.glsl", "scene.json", "proxy.bin",
                           "photos/000.jpg", "photos/000_w.png"}) {
    EXPECT_TRUE(std::filesystem::is_regular_file(site / file)) << file;
  }

  // A smaller budget: smaller photos, and the site within it.
  const std::filesystem::path small = tmp.path() / "small";
  const auto budget = RunCommand(Vdtm() + " export-web " + Quote(kSample) + " " + Quote(small) + " --budget 1M");
  ASSERT_EQ(budget.exit_code, 0) << budget.err;
  size_t small_bytes = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(small)) {
    if (entry.is_regular_file()) small_bytes += entry.file_size();
  }
  EXPECT_LE(small_bytes, size_t{1} << 20);
  EXPECT_LT(ReadImageHeader(small / "photos" / "000.jpg").width, 640);

  // A held-out view: the browser against `vdtm render`, and both against the photograph.
  const std::filesystem::path heldout = kSample / "truth" / "heldout";
  Reconstruction views = ReadReconstruction(heldout / "sparse" / "0");
  views.RebuildIndex();
  const std::string view = "heldout_00_ring.png";
  const Camera& camera = views.CameraOf(*views.FindImageByName(view));
  const int w = static_cast<int>(camera.width), h = static_cast<int>(camera.height);
  const Shot shot = Screenshot(site, profile, tmp.path() / "heldout.png", FragmentOf(views, view), w, h);
  const std::filesystem::path rendered = tmp.path() / "render.png";
  const auto render = RunCommand(Vdtm() + " render " + Quote(kSample) + " --views " +
                                 Quote(heldout / "sparse" / "0") + " --view " + view + " -o " + Quote(rendered));
  ASSERT_EQ(render.exit_code, 0) << render.err;
  const FloatImage reference = ReadImageLinear(rendered);
  const FloatImage truth = ReadImageLinear(heldout / "images" / view);
  const ImageScore browser_vs_render = CompareImages(shot.linear, reference, &shot.covered);
  const ImageScore browser_vs_truth = CompareImages(shot.linear, truth, &shot.covered);
  const ImageScore render_vs_truth = CompareImages(reference, truth, &shot.covered);
  std::printf("held-out %s: covered %.1f%%; browser vs render %.2f dB; vs truth: browser %.2f dB, "
              "render %.2f dB\n", view.c_str(), 100.0 * shot.coverage, browser_vs_render.psnr,
              browser_vs_truth.psnr, render_vs_truth.psnr);
  EXPECT_GT(shot.coverage, 0.6);  // the proxy covers 77% of this view
  EXPECT_GE(browser_vs_render.psnr, 30.0);
  EXPECT_GE(browser_vs_truth.psnr, render_vs_truth.psnr - 1.0);

  // The camera convention: a photo's own view gives that photo back.
  Reconstruction model = ReadReconstruction(kSample / "sparse" / "0");
  model.RebuildIndex();
  const std::string photo = "photo_00.png";
  const Shot own = Screenshot(site, profile, tmp.path() / "own.png", FragmentOf(model, photo), w, h);
  // Scored where the photo itself is valid (its exported feather > 0: not masked, not the
  // reserved blue of its occluder), where its own weight (1 / epsilon) dominates the blend.
  const nlohmann::json scene = nlohmann::json::parse(test_util::ReadText(site / "scene.json"));
  std::string feather_file;
  for (const auto& p : scene["photos"]) {
    if (p["name"] == photo) feather_file = p["feather"];
  }
  ASSERT_FALSE(feather_file.empty());
  const FloatImage feather = ReadImageRaw1(site / feather_file);
  ASSERT_EQ(feather.width, w);
  FloatImage valid = own.covered;
  for (size_t i = 0; i < valid.data.size(); ++i) valid.data[i] *= feather.data[i] > 0.0f ? 1.0f : 0.0f;
  const ImageScore own_vs_photo = CompareImages(own.linear, ReadImageLinear(kSample / "images" / photo), &valid);
  std::printf("own view of %s: covered %.1f%%, %.2f dB against the photo over its valid %.1f%%\n",
              photo.c_str(), 100.0 * own.coverage, own_vs_photo.psnr, 100.0 * own_vs_photo.coverage);
  EXPECT_GT(own.coverage, 0.5);
  EXPECT_GE(own_vs_photo.psnr, 30.0);

  // No script or WebGL error, and the frame time of a scripted orbit (SwiftShader: on the CPU).
  const auto dom = Chromium(profile, w, h, "--dump-dom",
                            "file://" + (site / "index.html").string() + "#" + FragmentOf(views, view) + "&bench=3");
  ASSERT_EQ(dom.exit_code, 0) << dom.err;
  EXPECT_EQ(ConsoleMessages(dom.err), "");
  EXPECT_NE(dom.out.find("<title>vdtm ready</title>"), std::string::npos) << dom.out.substr(0, 2000);
  EXPECT_NE(dom.out.find("<pre id=\"errors\"></pre>"), std::string::npos);
  // The camera the page reports back (and writes into its URL) is the one the URL set.
  std::smatch match;
  ASSERT_TRUE(std::regex_search(dom.out, match, std::regex("\"camera\":\"pos=([-0-9.e]+),([-0-9.e]+),([-0-9.e]+)&amp;q=([-0-9.e]+),([-0-9.e]+),([-0-9.e]+),([-0-9.e]+)")));
  const Image* heldout_image = views.FindImageByName(view);
  const glm::dvec3 center = heldout_image->CenterInWorld();
  const glm::dquat q = heldout_image->cam_from_world.rotation;
  const double expected[7] = {center.x, center.y, center.z, q.w, q.x, q.y, q.z};
  for (int i = 0; i < 7; ++i) EXPECT_NEAR(std::stod(match[i + 1].str()), expected[i], 1e-6) << i;
  ASSERT_TRUE(std::regex_search(dom.out, match, std::regex("\"median_ms\":([0-9.]+)")));
  EXPECT_NE(dom.out.find("\"snapped\":\"photo_"), std::string::npos);  // N snapped to a photo
  std::printf("browser frame time (SwiftShader, %dx%d, median of 3): %s ms\n", w, h, match[1].str().c_str());
  EXPECT_GT(std::stod(match[1].str()), 0.0);
}

}  // namespace
}  // namespace vdtm
