// Prepared sources at scale (issue 13): the cache round trip, damaged entries, the memory budget
// (frames identical to the unbudgeted render, the store's peak under the budget), reuse across
// runs, and the error when one frame cannot fit.
#include <fcntl.h>
#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/image.h"
#include "importers/project.h"
#include "core/memory_budget.h"
#include "render/source_budget.h"
#include "render/camera_view.h"
#include "render_io/project_render.h"
#include "render/renderer.h"
#include "render/source_cache.h"
#include "synth/synth.h"
#include "test_util.h"
#include "testing/captures.h"

namespace vdtm {
namespace {

namespace fs = std::filesystem;
using test_util::TempDir;

// A synthetic capture of `photos` photos at 320 x 240 with 4 held-out views, written once per
// process into `dir`.
Project MakeCapture(const fs::path& dir, int photos) {
  SynthOptions synth = testing::SmallCapture(photos, 320, 240, 4);
  if (!fs::exists(dir / "proxy.ply")) GenerateSyntheticCapture(synth, dir);
  ProjectOptions options;
  options.project_dir = dir;
  return LoadProject(options);
}

Reconstruction HeldOut(const fs::path& dir) {
  Reconstruction heldout = ReadReconstruction(dir / "truth/heldout/sparse/0");
  heldout.RebuildIndex();
  return heldout;
}

std::vector<FloatImage> RenderHeldOut(const Renderer& renderer, const Reconstruction& views) {
  std::vector<FloatImage> frames;
  for (const Image& image : views.images) {
    frames.push_back(RenderCameraView(renderer, views.CameraOf(image), image.cam_from_world, 0, 0).rgba);
  }
  return frames;
}

size_t ExactlyEqualPixels(const FloatImage& a, const FloatImage& b) {
  EXPECT_EQ(a.data.size(), b.data.size());
  size_t same = 0;
  for (size_t i = 0; i + 3 < a.data.size(); i += 4) {
    same += std::equal(&a.data[i], &a.data[i] + 4, &b.data[i]);
  }
  return same;
}

// One photo of `project` prepared by `renderer` and written to its cache file in `dir`.
struct WrittenSource {
  SourceView view;
  SourceKey key;
  fs::path file;
};
WrittenSource WriteOne(const Project& project, const Image& image, Renderer& renderer,
                       const fs::path& dir) {
  const Camera& camera = project.model.CameraOf(image);
  const ProjectPhoto photo = LoadProjectPhoto(project, image);
  WrittenSource out;
  out.view = renderer.PrepareSource(image.name, camera, image.cam_from_world, photo.photo, photo.validity);
  out.key = SourceKeyOf(renderer, photo.content, camera, image.cam_from_world);
  out.file = SourceCachePath(dir, out.key);
  WriteSourceFile(out.file, out.key, out.view);
  return out;
}

// One source of a 6-photo capture prepared and written to the cache folder.
struct OneCachedSource {
  TempDir dir;
  Project project;
  Renderer renderer;
  const Image& image;
  const Camera& camera;
  WrittenSource written;
  OneCachedSource(const char* name, size_t index)
      : dir(name),
        project(MakeCapture(dir.path() / "capture", 6)),
        renderer(*project.mesh, RenderOptions{}),
        image(project.model.images[index]),
        camera(project.model.CameraOf(image)),
        written(WriteOne(project, image, renderer, dir.path())) {}
};

// Damage in place: a bit flipped in colour level 0 (its first byte follows the level table).
void FlipABitOfColourLevel0(const WrittenSource& written) {
  std::fstream f(written.file, std::ios::in | std::ios::out | std::ios::binary);
  const std::streamoff at = 40 + 24 * (written.view.color_levels() + written.view.depth_levels()) + 10;
  f.seekg(at);
  char c = 0;
  f.read(&c, 1);
  c ^= 0x10;
  f.seekp(at);
  f.write(&c, 1);
}

TEST(SourceCache, RoundTripKeepsEveryLevelAndMapsThemBack) {
  OneCachedSource one("cache_roundtrip", 0);
  Renderer& renderer = one.renderer;
  const Image& image = one.image;
  const Camera& camera = one.camera;
  const WrittenSource& written = one.written;
  const SourceView& view = written.view;
  const SourceKey& key = written.key;
  const fs::path& file = written.file;
  EXPECT_EQ(fs::file_size(file),
            40 + 24 * (view.color_levels() + view.depth_levels()) + view.BytesFrom(0));

  SourceView back = renderer.ShellOf(image.name, camera, image.cam_from_world);
  std::string why;
  ASSERT_TRUE(ReadSourceShell(file, key, &back, &why)) << why;
  EXPECT_EQ(back.first_resident, back.color_levels());
  EXPECT_EQ(back.color_levels(), view.color_levels());
  EXPECT_EQ(back.depth_levels(), view.depth_levels());
  EXPECT_TRUE(back.depth.back().resident());
  EXPECT_FALSE(back.color[0].resident());
  // Coarse levels first, then the rest: two mappings, every byte as prepared.
  ReadSourceLevels(file, 3, &back);
  EXPECT_EQ(back.first_resident, 3);
  EXPECT_FALSE(back.color[2].resident());
  ReadSourceLevels(file, 0, &back);
  for (int l = 0; l < view.color_levels(); ++l) {
    const size_t n = static_cast<size_t>(view.color[l].width) * view.color[l].height;
    ASSERT_EQ(back.color[l].width, view.color[l].width);
    EXPECT_EQ(0, std::memcmp(back.color[l].data(), view.color[l].data(), 4 * n)) << "level " << l;
  }
  for (int l = 0; l < view.depth_levels(); ++l) {
    const size_t n = static_cast<size_t>(view.depth[l].width) * view.depth[l].height;
    EXPECT_EQ(0, std::memcmp(back.depth[l].data16(), view.depth[l].data16(), 2 * n)) << "level " << l;
  }
  // Colour twice, depth once: a 320 x 240 photo's depth maps are level 0 and the resident
  // coarsest (160 x 120), which level 3 already uses.
  ASSERT_EQ(back.depth_levels(), 2);
  EXPECT_EQ(back.mappings.size(), 3u);

  // Another key (another pose, say) is not this entry.
  SourceKey other = key;
  other.low ^= 1;
  SourceView wrong = renderer.ShellOf(image.name, camera, image.cam_from_world);
  EXPECT_FALSE(ReadSourceShell(file, other, &wrong, &why));
  EXPECT_EQ(why, "key mismatch");
}

TEST(SourceCache, AnEvictedSourceLoadedAgainIsHashedAgainOnlyWhenItsFileChanged) {
  OneCachedSource one("cache_verified", 2);
  const WrittenSource& written = one.written;
  // A fresh view each time: what a source evicted under the budget is loaded into again.
  const auto load = [&] {
    SourceView back = one.renderer.ShellOf(one.image.name, one.camera, one.image.cam_from_world);
    std::string why;
    EXPECT_TRUE(ReadSourceShell(written.file, written.key, &back, &why)) << why;
    ReadSourceLevels(written.file, 0, &back);
    EXPECT_EQ(0, std::memcmp(back.color[0].data(), written.view.color[0].data(),
                             4 * static_cast<size_t>(back.color[0].width) * back.color[0].height));
  };
  const size_t before = SourceLevelsHashed();
  load();
  const size_t first = SourceLevelsHashed() - before;
  EXPECT_EQ(first, static_cast<size_t>(written.view.color_levels() + written.view.depth_levels() - 1))
      << "every level but the shell's coarsest depth, hashed at the first load";
  load();
  load();
  EXPECT_EQ(SourceLevelsHashed() - before, first) << "loaded again, hashed again";

  // Written in place (a new modification time): verified again, and the damage is found.
  FlipABitOfColourLevel0(written);
  fs::last_write_time(written.file, fs::last_write_time(written.file) + std::chrono::seconds(2));
  try {
    load();
    ADD_FAILURE() << "a level damaged after its first load was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), written.file.string() + ": checksum mismatch in colour level 0 (a "
                                                              "damaged cache entry: delete it to prepare again)");
  }
}

TEST(SourceCache, DamagedEntriesAreRefusedWithTheFileAndLevel) {
  OneCachedSource one("cache_damaged", 1);
  const TempDir& dir = one.dir;
  const Project& project = one.project;
  Renderer& renderer = one.renderer;
  const Image& image = one.image;
  const Camera& camera = one.camera;
  const WrittenSource& written = one.written;
  const SourceKey& key = written.key;
  const fs::path& file = written.file;

  FlipABitOfColourLevel0(written);
  SourceView back = renderer.ShellOf(image.name, camera, image.cam_from_world);
  std::string why;
  ASSERT_TRUE(ReadSourceShell(file, key, &back, &why)) << why;
  try {
    ReadSourceLevels(file, 0, &back);
    ADD_FAILURE() << "a damaged level was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), file.string() + ": checksum mismatch in colour level 0 (a "
                                                      "damaged cache entry: delete it to prepare again)");
  }

  // Truncated (a copy cut short by a full disk): refused at open, so the caller prepares again.
  fs::resize_file(file, fs::file_size(file) - 100);
  SourceView cut = renderer.ShellOf(image.name, camera, image.cam_from_world);
  EXPECT_FALSE(ReadSourceShell(file, key, &cut, &why));
  EXPECT_NE(why.find("truncated"), std::string::npos) << why;

  // And AddProjectSources does prepare it again, replacing the entry.
  Renderer again(*project.mesh, RenderOptions{}, SourceStoreOptions{0, dir.path()});
  const PrepareReport report = AddProjectSources(project, {}, &again);
  EXPECT_EQ(report.prepared, project.model.images.size());
  SourceView fixed = again.ShellOf(image.name, camera, image.cam_from_world);
  EXPECT_TRUE(ReadSourceShell(file, key, &fixed, &why)) << why;
}

TEST(SourceStore, BudgetForTenOfFortyEightPhotosRendersTheSameFrames) {
  const TempDir dir("store_budget");
  const Project project = MakeCapture(dir.path() / "capture", 48);
  const Reconstruction heldout = HeldOut(dir.path() / "capture");
  // At most 8 photos per frame (preselection), so that one frame fits in a budget for 10.
  RenderOptions options;
  options.preselect = 8;

  Renderer unbudgeted(*project.mesh, options);
  AddProjectSources(project, {}, &unbudgeted);
  const std::vector<FloatImage> expected = RenderHeldOut(unbudgeted, heldout);

  size_t one_photo = 0, shells = 0;
  for (const SourceView& v : unbudgeted.sources()) {
    one_photo = std::max(one_photo, v.BytesFrom(0));
    shells += v.BytesFrom(v.color_levels());
  }
  // Room for every photo's shell and ten whole photos: far less than all 48.
  const size_t budget = shells + 10 * one_photo;
  Renderer budgeted(*project.mesh, options, SourceStoreOptions{budget, dir.path() / "cache"});
  fs::create_directories(dir.path() / "cache");
  const PrepareReport report = AddProjectSources(project, {}, &budgeted);
  EXPECT_EQ(report.prepared, 48u);
  const std::vector<FloatImage> frames = RenderHeldOut(budgeted, heldout);
  ASSERT_EQ(frames.size(), expected.size());
  const Image& first = heldout.images[0];
  EXPECT_EQ(RenderCameraView(budgeted, heldout.CameraOf(first), first.cam_from_world, 0, 0)
                .result.dropped_for_budget,
            0);
  for (size_t v = 0; v < frames.size(); ++v) {
    EXPECT_EQ(ExactlyEqualPixels(frames[v], expected[v]), expected[v].data.size() / 4) << "view " << v;
  }
  const SourceStore::Stats stats = budgeted.store().stats();
  std::printf("48 photos, all sources %zu bytes, budget %zu: peak resident %zu, %zu loads, %zu evictions\n",
              shells + 48 * one_photo, budget, stats.peak_resident_bytes, stats.loads, stats.evictions);
  EXPECT_LE(stats.peak_resident_bytes, budget);
  EXPECT_LT(budget, shells + 48 * one_photo / 3);
  EXPECT_GT(stats.evictions, 0u);

  // A second run reads every photo from the cache and renders the same frames.
  Renderer warm(*project.mesh, options, SourceStoreOptions{budget, dir.path() / "cache"});
  const PrepareReport second = AddProjectSources(project, {}, &warm);
  EXPECT_EQ(second.cache_hits, 48u);
  EXPECT_EQ(second.prepared, 0u);
  const std::vector<FloatImage> again = RenderHeldOut(warm, heldout);
  EXPECT_EQ(ExactlyEqualPixels(again[0], expected[0]), expected[0].data.size() / 4);
}

TEST(SourceStore, AFrameOverTheBudgetBlendsFromItsBestPhotosDownToKPlusOne) {
  const TempDir dir("store_drop");
  const Project project = MakeCapture(dir.path() / "capture", 12);
  const Reconstruction heldout = HeldOut(dir.path() / "capture");
  fs::create_directories(dir.path() / "cache");
  RenderOptions options;
  options.fill_limit = 1.0;  // every hole filled, so both frames cover the same pixels
  Renderer probe(*project.mesh, options);
  AddProjectSources(project, {}, &probe);
  size_t one_photo = 0, shells = 0;
  for (const SourceView& v : probe.sources()) {
    one_photo = std::max(one_photo, v.BytesFrom(0));
    shells += v.BytesFrom(v.color_levels());
  }
  const Image& view = heldout.images[0];
  const ViewRender full = RenderCameraView(probe, heldout.CameraOf(view), view.cam_from_world, 0, 0);
  EXPECT_EQ(full.result.dropped_for_budget, 0);
  // Room for 6 whole photos: the k + 1 = 5 best fit, not all 12 the frame keeps.
  const size_t budget = shells + 6 * one_photo;
  Renderer renderer(*project.mesh, options, SourceStoreOptions{budget, dir.path() / "cache"});
  AddProjectSources(project, {}, &renderer);
  const ViewRender r = RenderCameraView(renderer, heldout.CameraOf(view), view.cam_from_world, 0, 0);
  EXPECT_GT(r.result.dropped_for_budget, 0);
  EXPECT_LE(r.result.dropped_for_budget, 12 - 5);
  EXPECT_LE(renderer.store().stats().peak_resident_bytes, budget);
  // Still the picture of the scene: the same pixels covered, colours close to the full blend's.
  double squared = 0.0;
  size_t covered = 0;
  for (size_t i = 0; i + 3 < full.rgba.data.size(); i += 4) {
    EXPECT_EQ(full.rgba.data[i + 3] > 0.0f, r.rgba.data[i + 3] > 0.0f);
    if (!(full.rgba.data[i + 3] > 0.0f)) continue;
    ++covered;
    for (int c = 0; c < 3; ++c) {
      const double d = LinearToSrgb(full.rgba.data[i + c]) - LinearToSrgb(r.rgba.data[i + c]);
      squared += d * d;
    }
  }
  const double psnr = 10.0 * std::log10(1.0 / (squared / (3.0 * covered)));
  std::printf("budget for 6 of 12 photos: %d left out, %.1f dB against the full blend\n",
              r.result.dropped_for_budget, psnr);
  EXPECT_GT(psnr, 25.0);
}

TEST(SourceStore, AFrameThatCannotFitNamesTheFlag) {
  const TempDir dir("store_too_small");
  const Project project = MakeCapture(dir.path() / "capture", 12);
  const Reconstruction heldout = HeldOut(dir.path() / "capture");
  fs::create_directories(dir.path() / "cache");
  Renderer renderer(*project.mesh, RenderOptions{}, SourceStoreOptions{1 << 20, dir.path() / "cache"});
  AddProjectSources(project, {}, &renderer);
  const Image& view = heldout.images[0];
  try {
    RenderCameraView(renderer, heldout.CameraOf(view), view.cam_from_world, 0, 0);
    ADD_FAILURE() << "a frame over the budget rendered";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind("one frame needs ", 0), 0u) << what;
    EXPECT_NE(what.find("but --memory-budget leaves 1.0 MB for sources; raise --memory-budget, or "
                        "lower -k, --preselect or the frame size"),
              std::string::npos)
        << what;
  }
  // The store is usable afterwards: nothing stays pinned.
  EXPECT_LE(renderer.store().stats().resident_bytes, size_t{1} << 20);
}

TEST(SourceStore, APoseChangeIsACacheMiss) {
  const TempDir dir("store_pose");
  Project project = MakeCapture(dir.path() / "capture", 6);
  fs::create_directories(dir.path() / "cache");
  const SourceStoreOptions store{0, dir.path() / "cache"};
  Renderer first(*project.mesh, RenderOptions{}, store);
  EXPECT_EQ(AddProjectSources(project, {}, &first).prepared, 6u);
  project.model.images[2].cam_from_world.translation.x += 1e-6;
  Renderer second(*project.mesh, RenderOptions{}, store);
  const PrepareReport report = AddProjectSources(project, {}, &second);
  EXPECT_EQ(report.cache_hits, 5u);
  EXPECT_EQ(report.prepared, 1u);
}

TEST(SourceStore, TheCacheLimitRemovesOtherProjectsLeastRecentlyUsedEntriesNeverThisOnes) {
  const TempDir dir("store_limit");
  const Project project = MakeCapture(dir.path() / "capture", 6);
  const fs::path cache = dir.path() / "cache";
  fs::create_directories(cache);
  SourceStoreOptions store{0, cache};
  {
    Renderer first(*project.mesh, RenderOptions{}, store);
    ASSERT_EQ(AddProjectSources(project, {}, &first).prepared, 6u);
  }
  const CacheUsage own = MeasureCache(cache);
  ASSERT_EQ(own.files, 6u);
  // Two entries of other projects, 1 MiB each, last used 2000 s and 1000 s ago.
  constexpr size_t kMiB = size_t{1} << 20;
  const auto other = [&](const std::string& name, int age_seconds) {
    const fs::path file = cache / (name + ".vdtmsrc");
    std::ofstream(file, std::ios::binary) << std::string(kMiB, 'x');
    const struct timespec times[2] = {{::time(nullptr) - age_seconds, 0}, {0, UTIME_OMIT}};
    EXPECT_EQ(::utimensat(AT_FDCWD, file.c_str(), times, 0), 0);
    return file;
  };
  const fs::path older = other(std::string(32, 'a'), 2000), newer = other(std::string(32, 'b'), 1000);

  // Room for this project and one of them: the one used longer ago goes.
  store.cache_limit_bytes = own.bytes + kMiB + kMiB / 2;
  {
    Renderer second(*project.mesh, RenderOptions{}, store);
    const PrepareReport report = AddProjectSources(project, {}, &second);
    EXPECT_EQ(report.cache_hits, 6u);
    EXPECT_EQ(report.pruned.files, 1u);
    EXPECT_EQ(report.pruned.bytes, kMiB);
  }
  EXPECT_FALSE(fs::exists(older));
  EXPECT_TRUE(fs::exists(newer));
  // A limit this project alone exceeds: every other entry goes, none of this project's.
  store.cache_limit_bytes = 1;
  {
    Renderer third(*project.mesh, RenderOptions{}, store);
    const PrepareReport report = AddProjectSources(project, {}, &third);
    EXPECT_EQ(report.cache_hits, 6u);
    EXPECT_EQ(report.pruned.files, 1u);
  }
  EXPECT_FALSE(fs::exists(newer));
  EXPECT_EQ(MeasureCache(cache).files, 6u);
  EXPECT_EQ(MeasureCache(cache).bytes, own.bytes);
}

TEST(Srgb8, EveryCodeRoundTripsAndEncodingRoundsToTheNearestCode) {
  const float* decode = SrgbDecodeTable();
  for (int c = 0; c < 256; ++c) {
    EXPECT_EQ(EncodeSrgb8(decode[c]), c);
    EXPECT_FLOAT_EQ(decode[c], SrgbToLinear(c / 255.0f));
  }
  for (int i = 0; i <= 1000; ++i) {
    const float linear = i / 1000.0f;
    const float exact = LinearToSrgb(linear) * 255.0f;
    EXPECT_LE(std::abs(EncodeSrgb8(linear) - exact), 0.56f) << linear;
  }
  EXPECT_EQ(EncodeSrgb8(-1.0f), 0);
  EXPECT_EQ(EncodeSrgb8(2.0f), 255);
}

TEST(SourceCommand, TheCacheNeverLiesInsideAnInputAndTheBudgetIsPrinted) {
  const TempDir dir("cache_inside");
  const fs::path capture = dir.path() / "capture";
  MakeCapture(capture, 6);
  using test_util::Quote;
  const test_util::CommandResult inside = test_util::RunCommand(
      test_util::Vdtm() + " render " + Quote(capture) + " --view photo_00.png -o " +
      Quote(dir.path() / "v.png") + " --cache " + Quote(capture / "images/../images/cache"));
  EXPECT_EQ(inside.exit_code, 1);
  EXPECT_NE(inside.err.find("--cache lies inside the photos folder"), std::string::npos) << inside.err;
  EXPECT_FALSE(fs::exists(capture / "images/cache"));

  const test_util::CommandResult info = test_util::RunCommand(
      test_util::Vdtm() + " info " + Quote(capture) + " --memory-budget 3G --cache " +
      Quote(dir.path() / "cache"));
  EXPECT_EQ(info.exit_code, 0) << info.err;
  EXPECT_NE(info.out.find("memory    budget 3.22 GB (--memory-budget;"), std::string::npos) << info.out;
  EXPECT_NE(info.out.find("cache     " + (dir.path() / "cache").string() + ": 0 prepared sources"),
            std::string::npos)
      << info.out;

  const test_util::CommandResult prepare = test_util::RunCommand(
      test_util::Vdtm() + " prepare " + Quote(capture) + " --cache " + Quote(dir.path() / "cache"));
  EXPECT_EQ(prepare.exit_code, 0) << prepare.err;
  EXPECT_NE(prepare.out.find("prepared 6 of 6 photos"), std::string::npos) << prepare.out;
  const test_util::CommandResult again = test_util::RunCommand(
      test_util::Vdtm() + " prepare " + Quote(capture) + " --cache " + Quote(dir.path() / "cache"));
  EXPECT_NE(again.out.find("prepared 0 of 6 photos"), std::string::npos) << again.out;
  EXPECT_NE(again.out.find("holds 6 sources"), std::string::npos) << again.out;
}

}  // namespace
}  // namespace vdtm
