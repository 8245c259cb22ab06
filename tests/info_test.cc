// `vdtm info` on the real capture (text model, no mesh), on COLMAP's own binary conversion of it,
// and on broken projects.
#include <algorithm>
#include <filesystem>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "test_util.h"

namespace vdtm {
namespace {

namespace fs = std::filesystem;
using test_util::Quote;
using test_util::RunCommand;
using test_util::Vdtm;

TEST(InfoCommand, LundDoorTextModelWithoutMesh) {
  const fs::path project = test_util::SharedDataset("lund_door");
  if (!fs::exists(project)) GTEST_SKIP() << "dataset missing: " << project;
  const auto text = RunCommand(Vdtm() + " info " + Quote(project));
  ASSERT_EQ(text.exit_code, 0) << text.err;
  EXPECT_NE(text.out.find("SIMPLE_RADIAL 1296x1936"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("12 registered, 12 files ok"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("mesh      none"), std::string::npos) << text.out;

  const auto json = RunCommand(Vdtm() + " info --json " + Quote(project));
  ASSERT_EQ(json.exit_code, 0) << json.err;
  const auto report = nlohmann::json::parse(json.out);
  EXPECT_TRUE(report["usable"].get<bool>());
  EXPECT_EQ(report["cameras"][0]["model"], "SIMPLE_RADIAL");
  EXPECT_EQ(report["points3D"]["count"], 11384);
  EXPECT_TRUE(report["mesh"].is_null());
  EXPECT_EQ(report["photos"].size(), 12u);
  EXPECT_NEAR(report["points3D"]["mean_reprojection_error"].get<double>(), 0.36, 0.02);
}

TEST(InfoCommand, LundDoorBinaryFromColmapAgreesWithText) {
  const fs::path project = test_util::SharedDataset("lund_door");
  if (!fs::exists(project)) GTEST_SKIP() << "dataset missing: " << project;
  if (!test_util::HaveColmap()) GTEST_SKIP() << "colmap is not installed (cmake/setup.sh installs it)";
  test_util::TempDir dir("info_bin");
  const fs::path bin = dir.path() / "sparse";
  fs::create_directories(bin);
  const auto convert = RunCommand("QT_QPA_PLATFORM=offscreen colmap model_converter --input_path " +
                           Quote(project / "sparse" / "0") + " --output_path " + Quote(bin) +
                           " --output_type BIN");
  ASSERT_EQ(convert.exit_code, 0) << convert.out << convert.err;
  ASSERT_TRUE(fs::exists(bin / "points3D.bin"));
  const auto from_text = nlohmann::json::parse(RunCommand(Vdtm() + " info --json " + Quote(project)).out);
  const auto result = RunCommand(Vdtm() + " info --json " + Quote(project) + " --sparse " + Quote(bin));
  ASSERT_EQ(result.exit_code, 0) << result.err;
  const auto from_bin = nlohmann::json::parse(result.out);
  EXPECT_EQ(from_bin["paths"]["format"], "binary");
  EXPECT_EQ(from_bin["cameras"], from_text["cameras"]);
  EXPECT_EQ(from_bin["points3D"]["count"], from_text["points3D"]["count"]);
  // COLMAP's writer may order the images differently: match them by name.
  ASSERT_EQ(from_bin["photos"].size(), 12u);
  for (const auto& photo : from_bin["photos"]) {
    const auto match = std::find_if(from_text["photos"].begin(), from_text["photos"].end(),
                                    [&](const auto& p) { return p["name"] == photo["name"]; });
    ASSERT_NE(match, from_text["photos"].end()) << photo["name"];
    for (size_t k = 0; k < 3; ++k) {
      EXPECT_NEAR(photo["centre"][k].get<double>(), (*match)["centre"][k].get<double>(), 1e-9);
    }
  }
}

TEST(InfoCommand, MissingImageFailsWithItsName) {
  const fs::path source = test_util::SharedDataset("lund_door");
  if (!fs::exists(source)) GTEST_SKIP() << "dataset missing: " << source;
  test_util::TempDir dir("info_missing");
  fs::copy(source / "sparse", dir.path() / "sparse", fs::copy_options::recursive);
  fs::create_directories(dir.path() / "images");
  for (const auto& entry : fs::directory_iterator(source / "images")) {
    if (entry.path().filename() != "DSC_0007.JPG") {
      fs::create_symlink(fs::absolute(entry.path()), dir.path() / "images" / entry.path().filename());
    }
  }
  const auto result = RunCommand(Vdtm() + " info " + Quote(dir.path()));
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_NE(result.err.find("vdtm: error: " + (dir.path() / "images" / "DSC_0007.JPG").string() +
                            ": image file not found"),
            std::string::npos)
      << result.err;
  EXPECT_NE(result.out.find("12 registered, 11 files ok, 1 with problems"), std::string::npos) << result.out;
}

TEST(InfoCommand, BrokenModelFailsWithFileAndLine) {
  test_util::TempDir dir("info_broken");
  fs::create_directories(dir.path() / "images");
  fs::create_directories(dir.path() / "sparse" / "0");
  std::ofstream(dir.path() / "sparse" / "0" / "cameras.txt") << "# c\n1 PINHOLE 640 480 500 500 320\n";
  std::ofstream(dir.path() / "sparse" / "0" / "images.txt") << "";
  std::ofstream(dir.path() / "sparse" / "0" / "points3D.txt") << "";
  const auto result = RunCommand(Vdtm() + " info " + Quote(dir.path()));
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_EQ(result.err, "vdtm: error: " + (dir.path() / "sparse" / "0" / "cameras.txt").string() +
                            ":2: camera 1 (PINHOLE) has 3 parameters; expected 4 (fx, fy, cx, cy)\n");
}

TEST(InfoCommand, NotAProject) {
  const auto result = RunCommand(Vdtm() + " info /nonexistent/project");
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_EQ(result.err,
            "vdtm: error: /nonexistent/project: project folder not found; expected a COLMAP "
            "workspace (images/, sparse/0/ or sparse/, optional masks/ and proxy.ply or "
            "meshed-poisson.ply)\n");
}

TEST(InfoCommand, InputsAreNeverModified) {
  const fs::path project = test_util::SharedDataset("lund_door");
  if (!fs::exists(project)) GTEST_SKIP() << "dataset missing: " << project;
  const auto before = fs::last_write_time(project / "sparse" / "0" / "points3D.txt");
  size_t entries_before = 0;
  for ([[maybe_unused]] const auto& e : fs::recursive_directory_iterator(project)) ++entries_before;
  ASSERT_EQ(RunCommand(Vdtm() + " info " + Quote(project)).exit_code, 0);
  size_t entries_after = 0;
  for ([[maybe_unused]] const auto& e : fs::recursive_directory_iterator(project)) ++entries_after;
  EXPECT_EQ(entries_before, entries_after);
  EXPECT_EQ(before, fs::last_write_time(project / "sparse" / "0" / "points3D.txt"));
}

}  // namespace
}  // namespace vdtm
