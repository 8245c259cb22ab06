// Photos of more than 8 bits (issue 13): 16-bit PNG and EXR photos are kept as half floats
// (TexelFormat::kHalf), so rendering at a source camera gives back their low bits and values
// above 1, where 8-bit storage rounds the first away and clips the second; the cache keeps
// them byte for byte.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include "eval/metrics.h"
#include "importers/colmap/colmap_io.h"
#include "importers/image_io.h"
#include "importers/project.h"
#include "render/camera_view.h"
#include "render/renderer.h"
#include "render/source_cache.h"
#include "render_io/project_render.h"
#include "synth/synth.h"
#include "test_util.h"
#include "testing/captures.h"

namespace vdtm {
namespace {

namespace fs = std::filesystem;
using test_util::TempDir;

void WriteWithOiio(const fs::path& path, int width, int height, OIIO::TypeDesc type,
                   const std::vector<float>& rgb) {
  auto out = OIIO::ImageOutput::create(path.string());
  ASSERT_TRUE(out) << path;
  const OIIO::ImageSpec spec(width, height, 3, type);
  ASSERT_TRUE(out->open(path.string(), spec)) << out->geterror();
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, rgb.data())) << out->geterror();
  ASSERT_TRUE(out->close());
}

// A 6-photo synthetic capture whose photos are rewritten with detail 8 bits cannot hold: as
// 16-bit PNG (sRGB codes plus a +-0.4 / 255 pattern), or, with `exr`, as linear EXR scaled by
// 4 (values up to 4; the model's image names and the masks follow the new extension). With
// `radial`, the camera becomes SIMPLE_RADIAL with k = 0: the same projection, through the
// resampling path of distorted cameras.
Project MakeWideCapture(const fs::path& dir, bool exr, bool radial = false, int photos = 6) {
  GenerateSyntheticCapture(testing::SmallCapture(photos, 160, 120, 1), dir);
  Reconstruction model = ReadReconstruction(dir / "sparse/0");
  if (radial) {
    for (Camera& camera : model.cameras) {
      EXPECT_EQ(camera.model, CameraModelId::kPinhole);
      const std::vector<double> p = camera.params;  // fx, fy, cx, cy
      camera.model = CameraModelId::kSimpleRadial;
      camera.params = {0.5 * (p[0] + p[1]), p[2], p[3], 0.0};
    }
  }
  for (Image& image : model.images) {
    const fs::path png = dir / "images" / image.name;
    const FloatImage linear = ReadImageLinear(png);
    std::vector<float> rgb(linear.data.size());
    for (int y = 0; y < linear.height; ++y) {
      for (int x = 0; x < linear.width; ++x) {
        const float detail = 0.4f / 255.0f * static_cast<float>((x + 2 * y) % 3 - 1);
        for (int c = 0; c < 3; ++c) {
          const size_t i = 3 * (static_cast<size_t>(y) * linear.width + x) + c;
          rgb[i] = exr ? 4.0f * linear.data[i]
                       : std::clamp(LinearToSrgb(linear.data[i]) + detail, 0.0f, 1.0f);
        }
      }
    }
    if (!exr) {
      WriteWithOiio(png, linear.width, linear.height, OIIO::TypeDesc::UINT16, rgb);
      continue;
    }
    const std::string name = fs::path(image.name).replace_extension(".exr").string();
    WriteWithOiio(dir / "images" / name, linear.width, linear.height, OIIO::TypeDesc::HALF, rgb);
    fs::remove(png);
    const fs::path mask = dir / "masks" / (image.name + ".png");
    if (fs::exists(mask)) fs::rename(mask, dir / "masks" / (name + ".png"));
    image.name = name;
  }
  model.RebuildIndex();
  WriteReconstruction(model, dir / "sparse/0", ColmapFormat::kBinary);
  for (const char* file : {"cameras.txt", "images.txt", "points3D.txt"}) fs::remove(dir / "sparse/0" / file);
  ProjectOptions options;
  options.project_dir = dir;
  return LoadProject(options);
}

struct SelfRender {
  ImageScore score;       // against the photo as ReadImageLinear decodes it
  float brightest = 0.0f;  // the largest rendered channel value
  TexelFormat format = TexelFormat::kSrgb8;
  size_t cache_hits = 0;
  FloatImage half_size;  // the same view at half the size: mip level 1 and coarser
};

// Photo `index` rendered at its own camera from all the capture's photos, stored at `precision`
// (exposure compensation off, so the render is the photo itself).
SelfRender RenderAtSource(const Project& project, size_t index, SourcePrecision precision,
                          SourceStoreOptions store = {}) {
  RenderOptions options;
  options.exposure = false;
  options.source.precision = precision;
  Renderer renderer(*project.mesh, options, std::move(store));
  SelfRender out;
  out.cache_hits = AddProjectSources(project, {}, &renderer).cache_hits;
  const Image& image = project.model.images[index];
  const FloatImage photo = ReadImageLinear(project.ImagePath(image));
  const FloatImage validity = LoadValidity(project, image, photo);
  const ViewRender view = RenderCameraView(renderer, project.model.CameraOf(image), image.cam_from_world, 0, 0);
  FloatImage use(photo.width, photo.height, 1);
  for (int y = 0; y < photo.height; ++y) {
    for (int x = 0; x < photo.width; ++x) {
      use.at(x, y) = view.rgba.at(x, y, 3) > 0.0f && validity.at(x, y) > 0.0f ? 1.0f : 0.0f;
      for (int c = 0; c < 3; ++c) out.brightest = std::max(out.brightest, view.rgba.at(x, y, c));
    }
  }
  out.score = CompareImages(view.rgba, photo, &use);
  out.format = renderer.store().view(index).color[0].format;
  out.half_size = RenderCameraView(renderer, project.model.CameraOf(image), image.cam_from_world,
                                   photo.width / 2, photo.height / 2).rgba;
  return out;
}

TEST(WideSources, SixteenBitPhotosRenderWithTheirLowBits) {
  TempDir dir("wide_png");
  const Project project = MakeWideCapture(dir.path(), false);
  ASSERT_TRUE(ReadImageHeader(project.ImagePath(project.model.images[0])).wide);
  const SelfRender wide = RenderAtSource(project, 0, SourcePrecision::kAuto);
  const SelfRender eight = RenderAtSource(project, 0, SourcePrecision::k8);
  std::printf("16-bit PNG rendered at its camera: half floats %.1f dB, 8-bit storage %.1f dB\n",
              wide.score.psnr, eight.score.psnr);
  EXPECT_EQ(wide.format, TexelFormat::kHalf);
  EXPECT_EQ(eight.format, TexelFormat::kSrgb8);
  // 8 bits round the pattern away (58 dB measured); half floats keep it within their 11 bits
  // (84 dB measured).
  EXPECT_LT(eight.score.psnr, 62.0);
  EXPECT_GE(wide.score.psnr, eight.score.psnr + 20.0);
  // The command says how it keeps them (and, at 8 bits, says nothing of it).
  const test_util::CommandResult run = test_util::RunCommand(
      std::string(VDTM_EXE) + " render " + dir.path().string() + " --view photo_00.png --cache none -o " +
      (dir.path() / "out.exr").string());
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE((run.out + run.err).find("6 kept as half floats (photos of more than 8 bits; "
                                     "--source-precision 8 stores them in 8 bits"),
            std::string::npos)
      << run.out << run.err;
  const test_util::CommandResult run8 = test_util::RunCommand(
      std::string(VDTM_EXE) + " render " + dir.path().string() +
      " --view photo_00.png --cache none --source-precision 8 -o " + (dir.path() / "out8.exr").string());
  ASSERT_EQ(run8.exit_code, 0) << run8.err;
  EXPECT_EQ((run8.out + run8.err).find("half floats"), std::string::npos);
  const test_util::CommandResult info = test_util::RunCommand(std::string(VDTM_EXE) + " info " + dir.path().string());
  ASSERT_EQ(info.exit_code, 0) << info.err;
  EXPECT_NE(info.out.find("(photos of more than 8 bits kept as half floats; --source-precision 8 "
                          "halves their colour)"),
            std::string::npos)
      << info.out;
  // The coarser levels are the same image in either storage (premultiplied means).
  const ImageScore coarse = CompareImages(wide.half_size, eight.half_size);
  std::printf("at half size, half floats against 8 bits: %.1f dB\n", coarse.psnr);
  EXPECT_GE(coarse.psnr, 45.0);
}

TEST(WideSources, ExrPhotosKeepValuesAboveOne) {
  TempDir dir("wide_exr");
  const Project project = MakeWideCapture(dir.path(), true);
  const SelfRender wide = RenderAtSource(project, 1, SourcePrecision::kAuto);
  const SelfRender eight = RenderAtSource(project, 1, SourcePrecision::k8);
  std::printf("EXR photo (values up to 4) at its camera: half floats %.1f dB (brightest %.2f), "
              "8-bit %.1f dB (brightest %.2f)\n",
              wide.score.psnr, wide.brightest, eight.score.psnr, eight.brightest);
  EXPECT_EQ(wide.format, TexelFormat::kHalf);
  EXPECT_GT(wide.brightest, 2.0f);
  EXPECT_LE(eight.brightest, 1.0f);  // 8-bit sRGB clips at 1
  EXPECT_GE(wide.score.psnr, 45.0);
}

TEST(WideSources, ExrPhotosOfADistortedCameraKeepValuesAboveOne) {
  TempDir dir("wide_exr_radial");
  const Project project = MakeWideCapture(dir.path(), true, true);
  ASSERT_EQ(project.model.cameras[0].model, CameraModelId::kSimpleRadial);
  const SelfRender wide = RenderAtSource(project, 1, SourcePrecision::kAuto);
  std::printf("EXR photo of a SIMPLE_RADIAL camera at its camera: %.1f dB (brightest %.2f)\n",
              wide.score.psnr, wide.brightest);
  EXPECT_EQ(wide.format, TexelFormat::kHalf);
  EXPECT_GT(wide.brightest, 2.0f);
  EXPECT_GE(wide.score.psnr, 45.0);
}

TEST(WideSources, TheCacheKeepsHalfTexelsAndAWarmRenderEqualsTheColdOne) {
  TempDir dir("wide_cache");
  const Project project = MakeWideCapture(dir.path() / "capture", false);
  SourceStoreOptions store;
  store.cache_dir = dir.path() / "cache";
  fs::create_directories(store.cache_dir);
  const SelfRender cold = RenderAtSource(project, 2, SourcePrecision::kAuto, store);
  const SelfRender warm = RenderAtSource(project, 2, SourcePrecision::kAuto, store);
  EXPECT_EQ(warm.format, TexelFormat::kHalf);
  EXPECT_EQ(cold.cache_hits, 0u);
  EXPECT_EQ(warm.cache_hits, 6u);
  EXPECT_EQ(cold.score.psnr, warm.score.psnr);
  EXPECT_EQ(cold.brightest, warm.brightest);

  // One entry read back: every colour level's bytes as prepared, 8 per texel.
  RenderOptions options;
  options.exposure = false;
  Renderer renderer(*project.mesh, options);
  const Image& image = project.model.images[0];
  const Camera& camera = project.model.CameraOf(image);
  const ProjectPhoto photo = LoadProjectPhoto(project, image, SourcePrecision::kAuto);
  ASSERT_FALSE(photo.wide.empty());
  const SourceView view = PrepareProjectPhoto(renderer, project, photo);
  const SourceKey key = SourceKeyOf(renderer, photo.content, camera, image.cam_from_world);
  const fs::path file = SourceCachePath(dir.path(), key);
  WriteSourceFile(file, key, view);
  size_t texels = 0;
  for (const TexelLevel& level : view.color) texels += static_cast<size_t>(level.width) * level.height;
  size_t ids = 0;
  for (const DepthLevel& level : view.depth) ids += 2 * static_cast<size_t>(level.width) * level.height;
  EXPECT_EQ(view.BytesFrom(0), 8 * texels + ids);
  EXPECT_EQ(fs::file_size(file), 40 + 24 * (view.color_levels() + view.depth_levels()) + view.BytesFrom(0));
  SourceView back = renderer.ShellOf(image.name, camera, image.cam_from_world);
  std::string why;
  ASSERT_TRUE(ReadSourceShell(file, key, &back, &why)) << why;
  ReadSourceLevels(file, 0, &back);
  for (int l = 0; l < view.color_levels(); ++l) {
    ASSERT_EQ(back.color[l].format, TexelFormat::kHalf);
    EXPECT_EQ(0, std::memcmp(back.color[l].bytes(), view.color[l].bytes(), view.color[l].byte_count()))
        << "level " << l;
  }
  // A header naming another texel size (bytes 22-23) is no entry of this version.
  {
    std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
    const uint16_t five = 5;
    f.seekp(22);
    f.write(reinterpret_cast<const char*>(&five), sizeof(five));
  }
  SourceView damaged = renderer.ShellOf(image.name, camera, image.cam_from_world);
  EXPECT_FALSE(ReadSourceShell(file, key, &damaged, &why));
  EXPECT_EQ(why, "unknown texel size 5 (expected 4 or 8 bytes)");
  // The 8-bit decoding of the same photo is another entry.
  EXPECT_FALSE(ProjectPhotoContentKey(project, image, false) == photo.content);
}

TEST(WideSources, ABudgetForFiveOfTwelveWidePhotosRendersTheSameFrames) {
  TempDir dir("wide_budget");
  const Project project = MakeWideCapture(dir.path() / "capture", false, false, 12);
  RenderOptions options;
  options.k = 2;
  options.preselect = 4;  // so that one frame's photos fit a budget for five
  options.exposure = false;  // first the blend alone; exposure below
  Renderer unbudgeted(*project.mesh, options);
  AddProjectSources(project, {}, &unbudgeted);
  size_t one_photo = 0, shells = 0;
  for (const SourceView& v : unbudgeted.sources()) {
    ASSERT_EQ(v.color[0].format, TexelFormat::kHalf);
    one_photo = std::max(one_photo, v.BytesFrom(0));
    shells += v.BytesFrom(v.color_levels());
  }
  const size_t budget = shells + 5 * one_photo;
  fs::create_directories(dir.path() / "cache");
  Renderer budgeted(*project.mesh, options, SourceStoreOptions{budget, dir.path() / "cache"});
  AddProjectSources(project, {}, &budgeted);
  // Every photo's camera in turn: each frame keeps other photos, so the store evicts.
  for (const Image& image : project.model.images) {
    const Camera& camera = project.model.CameraOf(image);
    const ViewRender expected = RenderCameraView(unbudgeted, camera, image.cam_from_world, 0, 0);
    const ViewRender frame = RenderCameraView(budgeted, camera, image.cam_from_world, 0, 0);
    EXPECT_EQ(frame.result.dropped_for_budget, 0) << image.name;
    EXPECT_TRUE(frame.rgba.data == expected.rgba.data) << image.name;
  }
  const SourceStore::Stats stats = budgeted.store().stats();
  std::printf("12 wide photos, all sources %zu bytes, budget %zu: peak resident %zu, %zu evictions\n",
              shells + 12 * one_photo, budget, stats.peak_resident_bytes, stats.evictions);
  EXPECT_LE(stats.peak_resident_bytes, budget);
  EXPECT_GT(stats.evictions, 0u);

  // With exposure compensation: the estimate reads the photos a group at a time under this
  // budget, and its gains, hence the frames, are those of the unbudgeted run.
  options.exposure = true;
  Renderer roomy(*project.mesh, options);
  const ExposureEstimate all = AddProjectSources(project, {}, &roomy).exposure;
  EXPECT_EQ(all.groups, 1u);
  const fs::path cache2 = dir.path() / "cache2";  // not the first cache: no estimate to read
  fs::create_directories(cache2);
  Renderer tight(*project.mesh, options, SourceStoreOptions{budget, cache2});
  const ExposureEstimate grouped = AddProjectSources(project, {}, &tight).exposure;
  std::printf("exposure under the budget: %zu groups, %zu pairs (%zu without the budget)\n",
              grouped.groups, grouped.pairs, all.pairs);
  EXPECT_GE(grouped.groups, 2u);
  EXPECT_EQ(grouped.coarser_levels, 0);
  EXPECT_EQ(grouped.pairs, all.pairs);
  for (size_t j = 0; j < all.gains.size(); ++j) {
    EXPECT_EQ(grouped.gains[j], all.gains[j]) << "photo " << j;
  }
  const Image& first = project.model.images[0];
  const ViewRender a = RenderCameraView(roomy, project.model.CameraOf(first), first.cam_from_world, 0, 0);
  const ViewRender b = RenderCameraView(tight, project.model.CameraOf(first), first.cam_from_world, 0, 0);
  EXPECT_TRUE(a.rgba.data == b.rgba.data);
}

}  // namespace
}  // namespace vdtm
