// The matching plan of pipelines/photos_to_flyaround.sh (pipelines/matching_plan.sh), through
// `--print-plan`: which matcher a capture gets from its photo count, names and EXIF GPS, and the
// errors for a bad --matcher or --vocab-tree; and the second, wide-baseline SIFT pass, with a
// stand-in for COLMAP. No structure from motion runs; seconds.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "test_util.h"

namespace vdtm {
namespace {

namespace fs = std::filesystem;
using test_util::Quote;
using test_util::RunCommand;

std::string Script() {
  return "bash " + Quote(fs::path(VDTM_SOURCE_DIR) / "pipelines" / "photos_to_flyaround.sh");
}

// `count` photos named `stem`NNN.jpg in `dir`. With `gps`, each is a tiny JPEG whose EXIF carries
// a latitude and longitude (written by oiiotool, which cmake/setup.sh installs with OpenImageIO);
// else empty files: the plan reads names and EXIF only.
void WritePhotos(const fs::path& dir, const std::string& stem, int count, bool gps) {
  fs::create_directories(dir);
  const fs::path first = dir / (stem + "000.jpg");
  if (gps) {
    const auto made = RunCommand(
        "oiiotool --create 16x12 3 --attrib:type=float[3] GPS:Latitude 55,42,10 --attrib GPS:LatitudeRef N "
        "--attrib:type=float[3] GPS:Longitude 13,11,30 --attrib GPS:LongitudeRef E -o " + Quote(first));
    ASSERT_EQ(made.exit_code, 0) << made.err;
  } else {
    std::ofstream(first).put('\0');
  }
  for (int i = 1; i < count; ++i) {
    char name[64];
    std::snprintf(name, sizeof(name), "%s%03d.jpg", stem.c_str(), i);
    fs::copy_file(first, dir / name);
  }
}

test_util::CommandResult Plan(const fs::path& images, const std::string& flags) {
  return RunCommand(Script() + " " + Quote(images) + " " + Quote(images.parent_path() / "work") +
                    " --print-plan " + flags);
}

// Success when `run` exited 0 and printed `text`.
::testing::AssertionResult Says(const test_util::CommandResult& run, const std::string& text) {
  if (run.exit_code == 0 && run.out.find(text) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "exit " << run.exit_code << ", no \"" << text << "\" in:\n"
                                       << run.out << run.err;
}

class PipelinePlan : public ::testing::Test {
 protected:
  PipelinePlan() : dir_("pipeline_plan") {}
  test_util::TempDir dir_;
};

TEST_F(PipelinePlan, FewPhotosMatchEveryPairWideBaselineSiftWhereNeeded) {
  const auto run = Plan(fs::path(VDTM_SOURCE_DIR) / "sample_project" / "images", "");
  EXPECT_TRUE(Says(run, "plan: matcher exhaustive (24 photos, at most 40: every pair (276 pairs))"));
  EXPECT_TRUE(Says(run, "plan: plain SIFT, then SIFT with affine shape, domain-size pooling and guided "
                        "matching if plain leaves photos out; at most 4096 features per photo of at most 1600 px"));
  // --print-plan writes nothing.
  EXPECT_FALSE(fs::exists(fs::path(VDTM_SOURCE_DIR) / "sample_project" / "work"));
}

TEST_F(PipelinePlan, NumberedPhotosMatchSequentiallyLoopsOnlyWithATree) {
  const fs::path images = dir_.path() / "images";
  WritePhotos(images, "DSC_0", 41, false);
  const auto run = Plan(images, "");
  EXPECT_TRUE(Says(run, "plan: 41 photos; numbered in order: yes; 0 with EXIF GPS"));
  EXPECT_TRUE(Says(run, "plan: matcher sequential (41 photos, more than 40, numbered in order "
                        "(DSC_0000.jpg ... DSC_0040.jpg)"));
  EXPECT_TRUE(Says(run, "no loop detection (it needs --vocab-tree FILE)"));
  EXPECT_TRUE(Says(run, "plan: plain SIFT, then SIFT with affine shape, domain-size pooling and guided "
                        "matching if plain leaves photos out; at most 4096 features per photo of at most 1600 px"));

  const fs::path tree = dir_.path() / "tree.bin";
  std::ofstream(tree) << "tree";
  const auto loops = Plan(images, "--vocab-tree " + Quote(tree) + " --max-features 2000 --robust-sift");
  EXPECT_TRUE(Says(loops, "loop detection every 10 photos by the vocabulary tree"));
  EXPECT_TRUE(Says(loops, "plan: SIFT with affine shape, domain-size pooling and guided matching; at most "
                          "2000 features"));
  // The override, and the old flag for it.
  for (const std::string flags : {"--matcher exhaustive", "--sequential"}) {
    EXPECT_TRUE(Says(Plan(images, flags), flags == "--sequential"
                                              ? "plan: matcher sequential (--matcher sequential"
                                              : "plan: matcher exhaustive (--matcher exhaustive: every pair (820 pairs))"));
  }
}

TEST_F(PipelinePlan, UnorderedPhotosNeedATreeElseEveryPairWithANote) {
  const fs::path images = dir_.path() / "images";
  WritePhotos(images, "a", 25, false);
  WritePhotos(images, "b", 25, false);  // two cameras: a000 ... a024, b000 ...
  const auto run = Plan(images, "");
  EXPECT_TRUE(Says(run, "numbered in order: no"));
  EXPECT_TRUE(Says(run, "plan: matcher exhaustive (50 photos, more than 40, but not numbered in order"));
  EXPECT_TRUE(Says(run, "plan: note: give --vocab-tree FILE"));

  const fs::path tree = dir_.path() / "tree.bin";
  std::ofstream(tree) << "tree";
  const auto vocab = Plan(images, "--vocab-tree " + Quote(tree));
  EXPECT_TRUE(Says(vocab, "plan: matcher vocab_tree (50 photos"));
}

TEST_F(PipelinePlan, PhotosWithGpsMatchTheirNearest) {
  if (RunCommand("command -v oiiotool && command -v iinfo").exit_code != 0) {
    GTEST_SKIP() << "openimageio-tools missing (cmake/setup.sh installs them)";
  }
  const fs::path images = dir_.path() / "images";
  WritePhotos(images, "IMG_", 42, true);
  const auto run = Plan(images, "");
  EXPECT_TRUE(Says(run, "42 with EXIF GPS"));
  EXPECT_TRUE(Says(run, "plan: matcher spatial (42 photos, more than 40, all with EXIF GPS: each against "
                        "its 20 nearest)"));
}

TEST_F(PipelinePlan, BadRequestsNameTheFlag) {
  const fs::path images = dir_.path() / "images";
  WritePhotos(images, "p", 3, false);
  struct Case {
    std::string flags, error;
  };
  const Case cases[] = {
      {"--matcher fast", "photos_to_flyaround: error: --matcher: 'fast' is not one of exhaustive, sequential, "
                         "spatial, vocab, auto\n"},
      {"--matcher vocab", "photos_to_flyaround: error: --matcher vocab needs --vocab-tree FILE (a COLMAP "
                          "vocabulary tree; none is bundled)\n"},
      {"--vocab-tree " + Quote(dir_.path() / "missing.bin"),
       "photos_to_flyaround: error: --vocab-tree: " + (dir_.path() / "missing.bin").string() +
           ": no such readable file\n"},
      {"--matcher spatial", "photos_to_flyaround: error: --matcher spatial: none of the 3 photos in " +
                                images.string() + " carries a GPS position in its EXIF\n"},
      {"--max-features 0", "photos_to_flyaround: error: --max-features: '0' is not a positive whole number\n"},
      {"--matcher", "photos_to_flyaround: error: --matcher needs a value (see --help)\n"},
      {"--mesh", "photos_to_flyaround: error: --mesh needs a value (see --help)\n"},
  };
  for (const Case& c : cases) {
    const auto run = Plan(images, c.flags);
    EXPECT_EQ(run.exit_code, 1) << c.flags;
    EXPECT_EQ(run.err, c.error) << c.flags;
  }
  EXPECT_FALSE(fs::exists(dir_.path() / "work"));
}

// A stand-in for COLMAP on PATH: it records every command line in $STUB_LOG; its mapper registers
// 10 photos after plain SIFT and, after the wide-baseline SIFT, all of sample_project (its model,
// converted to binary by the real COLMAP at $REAL_COLMAP).
constexpr const char* kColmapStub = R"(#!/usr/bin/env bash
echo "$*" >> "$STUB_LOG"
arg() { local key=$1; shift; while [ $# -gt 1 ]; do [ "$1" = "$key" ] && { echo "$2"; return; }; shift; done; }
case "$1" in
  feature_extractor)
    db=$(arg --database_path "$@")
    if [[ " $* " == *" --SiftExtraction.estimate_affine_shape 1 "* ]]; then echo robust > "$db"; else echo plain > "$db"; fi ;;
  mapper)
    db=$(arg --database_path "$@"); out=$(arg --output_path "$@")
    mkdir -p "$out/0"
    if grep -q robust "$db"; then
      "$REAL_COLMAP" model_converter --input_path "$SAMPLE_MODEL" --output_path "$out/0" --output_type BIN >/dev/null
    else
      printf '\x0a\0\0\0\0\0\0\0' > "$out/0/images.bin"
    fi ;;
esac
)";

TEST_F(PipelinePlan, PhotosLeftOutByPlainSiftGetTheWideBaselineSettings) {
  if (!test_util::HaveColmap()) GTEST_SKIP() << "colmap is not installed (cmake/setup.sh installs it)";
  const fs::path sample = fs::path(VDTM_SOURCE_DIR) / "sample_project";
  const fs::path bin = dir_.path() / "bin";
  fs::create_directories(bin);
  std::ofstream(bin / "colmap") << kColmapStub;
  fs::permissions(bin / "colmap", fs::perms::owner_all);
  const fs::path log = dir_.path() / "colmap_calls.txt";
  const fs::path out = dir_.path() / "work";
  const std::string command =
      "REAL_COLMAP=$(command -v colmap) STUB_LOG=" + Quote(log) + " SAMPLE_MODEL=" + Quote(sample / "sparse" / "0") +
      " PATH=" + Quote(bin) + ":$PATH VDTM=" + test_util::Vdtm() + " " + Script() + " " + Quote(sample / "images") +
      " " + Quote(out) + " --mesh " + Quote(sample / "proxy.ply") + " -- --frames 2 --size 80x60 -q";
  const auto run = RunCommand(command);
  ASSERT_EQ(run.exit_code, 0) << run.out << run.err;
  EXPECT_TRUE(Says(run, "plain SIFT registers 10 of 24 photos; again with affine shape, domain-size pooling "
                        "and guided matching"));
  EXPECT_TRUE(Says(run, "registers 24 of 24 photos"));
  EXPECT_TRUE(fs::exists(out / "plain_sift" / "database.db"));
  EXPECT_TRUE(fs::exists(out / "flyaround.mp4"));

  // Plain first (COLMAP's mapper thresholds), then every option of the wide-baseline pass.
  std::istringstream calls(test_util::ReadText(log));
  std::vector<std::string> lines;
  for (std::string line; std::getline(calls, line);) lines.push_back(line);
  ASSERT_EQ(lines.size(), 6u) << test_util::ReadText(log);
  EXPECT_EQ(lines[0].rfind("feature_extractor", 0), 0u);
  EXPECT_EQ(lines[0].find("estimate_affine_shape"), std::string::npos) << lines[0];
  EXPECT_NE(lines[0].find("--SiftExtraction.max_image_size 1600 --SiftExtraction.max_num_features 4096"),
            std::string::npos) << lines[0];
  EXPECT_EQ(lines[1].rfind("exhaustive_matcher", 0), 0u);
  EXPECT_EQ(lines[1].find("guided_matching"), std::string::npos) << lines[1];
  EXPECT_EQ(lines[2].find("abs_pose_min_num_inliers"), std::string::npos) << lines[2];
  EXPECT_NE(lines[3].find("--SiftExtraction.estimate_affine_shape 1 --SiftExtraction.domain_size_pooling 1"),
            std::string::npos) << lines[3];
  EXPECT_NE(lines[4].find("--SiftMatching.guided_matching 1"), std::string::npos) << lines[4];
  EXPECT_NE(lines[5].find("--Mapper.abs_pose_min_num_inliers 15 --Mapper.abs_pose_min_inlier_ratio 0.15"),
            std::string::npos) << lines[5];

  // A second run reuses it all.
  const auto again = RunCommand(command);
  ASSERT_EQ(again.exit_code, 0) << again.out << again.err;
  EXPECT_TRUE(Says(again, "registers 24 of 24 photos"));
  EXPECT_EQ(test_util::ReadText(log).size(), [&] {
    size_t n = 0;
    for (const auto& line : lines) n += line.size() + 1;
    return n;
  }()) << "COLMAP ran again";
}

// A stand-in for COLMAP whose database is a real SQLite file (the pipeline counts its pairs and
// reads its photo names): matching records $STUB_PAIRS pairs, the mapper registers the first 20
// of sample_project's 24 photos (a model without points) until the pair list of the completion
// pass was imported, then all 24 (sample_project's model). model_converter is the real COLMAP.
constexpr const char* kSqliteColmapStub = R"stub(#!/usr/bin/env bash
echo "$*" >> "$STUB_LOG"
arg() { local key=$1; shift; while [ $# -gt 1 ]; do [ "$1" = "$key" ] && { echo "$2"; return; }; shift; done; }
db=$(arg --database_path "$@")
case "$1" in
  feature_extractor)
    sqlite3 "$db" "CREATE TABLE images(name TEXT); CREATE TABLE matches(pair_id INTEGER, rows INTEGER);"
    (cd "$(arg --image_path "$@")" && ls) | while read -r name; do sqlite3 "$db" "INSERT INTO images VALUES('$name');"; done ;;
  sequential_matcher)
    for i in $(seq "$STUB_PAIRS"); do echo "INSERT INTO matches VALUES($i, 0);"; done | sqlite3 "$db" ;;
  matches_importer)
    cp "$(arg --match_list_path "$@")" "$STUB_LOG.pairs"
    sqlite3 "$db" "CREATE TABLE imported(x INTEGER);" ;;
  mapper)
    out=$(arg --output_path "$@")
    mkdir -p "$out/0"
    if sqlite3 "$db" "SELECT 1 FROM imported;" >/dev/null 2>&1; then
      "$REAL_COLMAP" model_converter --input_path "$SAMPLE_MODEL" --output_path "$out/0" --output_type BIN >/dev/null
    else
      txt=$(mktemp -d)
      cp "$SAMPLE_MODEL/cameras.txt" "$txt/"
      : > "$txt/points3D.txt"
      grep -v '^#' "$SAMPLE_MODEL/images.txt" | awk 'NR % 2 == 1 && ++n <= 20 { print; print "" }' > "$txt/images.txt"
      "$REAL_COLMAP" model_converter --input_path "$txt" --output_path "$out/0" --output_type BIN >/dev/null
      rm -r "$txt"
    fi ;;
  model_converter) "$REAL_COLMAP" "$@" ;;
esac
)stub";

// Runs the pipeline on sample_project's photos with the SQLite stand-in, sequential matching and
// plain SIFT (one pass), the stand-in's matcher recording `pairs` pairs.
test_util::CommandResult RunWithSqliteStub(const fs::path& dir, int pairs) {
  const fs::path sample = fs::path(VDTM_SOURCE_DIR) / "sample_project";
  const fs::path bin = dir / "bin";
  fs::create_directories(bin);
  std::ofstream(bin / "colmap") << kSqliteColmapStub;
  fs::permissions(bin / "colmap", fs::perms::owner_all);
  return RunCommand("REAL_COLMAP=$(command -v colmap) STUB_LOG=" + Quote(dir / "colmap_calls.txt") +
                    " STUB_PAIRS=" + std::to_string(pairs) + " SAMPLE_MODEL=" + Quote(sample / "sparse" / "0") +
                    " PATH=" + Quote(bin) + ":$PATH VDTM=" + test_util::Vdtm() + " " + Script() + " " +
                    Quote(sample / "images") + " " + Quote(dir / "work") + " --matcher sequential --plain-sift --mesh " +
                    Quote(sample / "proxy.ply") + " -- --frames 2 --size 80x60 -q");
}

TEST_F(PipelinePlan, PhotosSequentialMatchingLeftOutAreMatchedWithEveryPhoto) {
  if (!test_util::HaveColmap()) GTEST_SKIP() << "colmap is not installed (cmake/setup.sh installs it)";
  if (std::system("command -v sqlite3 >/dev/null 2>&1") != 0) GTEST_SKIP() << "sqlite3 missing (cmake/setup.sh installs it)";
  const auto run = RunWithSqliteStub(dir_.path(), 100);
  ASSERT_EQ(run.exit_code, 0) << run.out << run.err;
  // 4 left out, each against the 23 others, the 6 pairs among them once: 86 <= 100 matched.
  EXPECT_TRUE(Says(run, "model " + (dir_.path() / "work" / "sparse" / "0").string() + " registers 20 of 24 photos"));
  EXPECT_TRUE(Says(run, "4 photos left out; each against every photo (86 pairs), then the mapper again"));
  EXPECT_TRUE(Says(run, "model " + (dir_.path() / "work" / "completion" / "sparse" / "0").string() +
                            " registers 24 of 24 photos"));
  EXPECT_TRUE(fs::exists(dir_.path() / "work" / "flyaround.mp4"));

  std::istringstream pairs(test_util::ReadText(dir_.path() / "colmap_calls.txt.pairs"));
  std::vector<std::string> lines;
  for (std::string line; std::getline(pairs, line);) lines.push_back(line);
  ASSERT_EQ(lines.size(), 86u);
  EXPECT_EQ(lines.front(), "photo_20.png photo_00.png");
  EXPECT_EQ(lines.back(), "photo_23.png photo_19.png");  // photo_23 with photo_20-22: listed with them
  const std::string calls = test_util::ReadText(dir_.path() / "colmap_calls.txt");
  EXPECT_NE(calls.find("matches_importer --database_path"), std::string::npos) << calls;
  EXPECT_NE(calls.find("--match_type pairs --SiftMatching.use_gpu 0\n"), std::string::npos) << calls;
}

TEST_F(PipelinePlan, TooManyLeftOutToMatchWithEveryPhotoKeepsTheModelAndSaysWhy) {
  if (!test_util::HaveColmap()) GTEST_SKIP() << "colmap is not installed (cmake/setup.sh installs it)";
  if (std::system("command -v sqlite3 >/dev/null 2>&1") != 0) GTEST_SKIP() << "sqlite3 missing (cmake/setup.sh installs it)";
  const auto run = RunWithSqliteStub(dir_.path(), 50);
  ASSERT_EQ(run.exit_code, 0) << run.out << run.err;
  EXPECT_TRUE(Says(run, "4 photos left out; matching them against every photo would be 86 pairs, more than the 50 "
                        "the plan matched: not tried (give --vocab-tree FILE, or --matcher exhaustive)"));
  EXPECT_EQ(test_util::ReadText(dir_.path() / "colmap_calls.txt").find("matches_importer"), std::string::npos);
  EXPECT_TRUE(fs::exists(dir_.path() / "work" / "flyaround.mp4"));
}

}  // namespace
}  // namespace vdtm
