// The rendering flags shared by render, flyaround, eval and bench (src/cli/render_flags.h):
// each parses to its option, and a bad value is an InputError naming the flag.
#include "cli/render_flags.h"

#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace vdtm::cli {
namespace {

RenderOptions Parse(const std::vector<std::string>& args) {
  CLI::App app{"test"};
  RenderFlags flags;
  AddRenderFlags(&app, &flags);
  std::vector<std::string> reversed(args.rbegin(), args.rend());  // CLI11 takes argv reversed
  app.parse(reversed);
  return flags.Resolve();
}

// The flag an InputError names, or "" if none was thrown.
std::string RejectingFlag(const std::vector<std::string>& args) {
  try {
    Parse(args);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(RenderFlags, CheaperModesParseToTheirOptions) {
  const RenderOptions defaults = Parse({});
  EXPECT_EQ(defaults.weights, WeightMode::kPixel);
  EXPECT_EQ(defaults.preselect, kPreselectAuto);
  EXPECT_EQ(defaults.supersample, 1);
  EXPECT_EQ(defaults.subdivide, 4);

  const RenderOptions o = Parse({"--weights", "subdivided", "--subdivide", "6", "--preselect", "12",
                                 "--supersample", "2", "--depth-scale", "0.5", "--no-mipmaps"});
  EXPECT_EQ(o.weights, WeightMode::kSubdivided);
  EXPECT_EQ(o.subdivide, 6);
  EXPECT_EQ(o.preselect, 12);
  EXPECT_EQ(o.PreselectCap(), 12);
  EXPECT_EQ(o.supersample, 2);
  EXPECT_DOUBLE_EQ(o.source.depth_map_scale, 0.5);
  EXPECT_FALSE(o.source.mipmaps);
  EXPECT_EQ(Parse({"--weights", "vertex"}).weights, WeightMode::kVertex);
  EXPECT_EQ(Parse({"--weights", "face"}).weights, WeightMode::kFace);
  EXPECT_EQ(Parse({"--preselect", "0"}).PreselectCap(), 0);
  EXPECT_EQ(Parse({"--preselect", "auto", "-k", "2"}).PreselectCap(), 16);
  EXPECT_EQ(Parse({"--preselect", "auto", "-k", "8"}).PreselectCap(), 36);
}

TEST(RenderFlags, BadValuesNameTheFlag) {
  EXPECT_NE(RejectingFlag({"--weights", "corner"}).find("--weights"), std::string::npos);
  EXPECT_NE(RejectingFlag({"--subdivide", "0"}).find("--subdivide"), std::string::npos);
  EXPECT_NE(RejectingFlag({"--subdivide", "33"}).find("--subdivide"), std::string::npos);
  EXPECT_NE(RejectingFlag({"--preselect", "-1"}).find("--preselect"), std::string::npos);
  EXPECT_NE(RejectingFlag({"--preselect", "many"}).find("--preselect"), std::string::npos);
  EXPECT_NE(RejectingFlag({"--preselect", "8x"}).find("--preselect"), std::string::npos);
  EXPECT_NE(RejectingFlag({"--supersample", "0"}).find("--supersample"), std::string::npos);
  EXPECT_NE(RejectingFlag({"--supersample", "5"}).find("--supersample"), std::string::npos);
  EXPECT_EQ(RejectingFlag({"--weights", "face", "--preselect", "3", "--supersample", "3"}), "");
}

}  // namespace
}  // namespace vdtm::cli
