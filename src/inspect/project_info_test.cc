// The report of `vdtm info`, made through the library alone on sample_project.
#include "inspect/project_info.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

namespace vdtm {
namespace {

namespace fs = std::filesystem;

TEST(ProjectInfo, SampleProjectThroughTheLibrary) {
  ProjectOptions project_options;
  project_options.project_dir = fs::path(VDTM_SOURCE_DIR) / "sample_project";
  const Project project = LoadProject(project_options);
  ASSERT_TRUE(project.mesh.has_value());

  const fs::path cache = fs::temp_directory_path() / ("vdtm_project_info_" + std::to_string(::getpid()));
  ProjectInfoOptions options;
  options.project_dir = project_options.project_dir;
  options.coverage_resolution = 64;
  options.prepared_cache_dir = cache;
  options.memory_budget = 1 << 30;
  options.memory_budget_given = true;
  options.cache_dir = cache;
  const ProjectInfo info = ComputeProjectInfo(project, options);

  EXPECT_TRUE(info.problems.empty());
  ASSERT_EQ(info.coverage.size(), project.model.images.size());
  for (double coverage : info.coverage) {
    EXPECT_GE(coverage, 0.0);
    EXPECT_LE(coverage, 1.0);
  }
  EXPECT_FALSE(info.camera_box.empty);
  EXPECT_FALSE(info.mesh_box.empty);
  EXPECT_TRUE(info.auto_path.has_value());

  const nlohmann::json json = ProjectInfoJson(project, info);
  EXPECT_TRUE(json["usable"].get<bool>());
  EXPECT_EQ(json["photos"].size(), project.model.images.size());
  EXPECT_EQ(json["points3D"]["count"], project.model.points3D.size());
  EXPECT_EQ(json["memory"]["budget_bytes"], size_t{1} << 30);

  char* text = nullptr;
  size_t size = 0;
  std::FILE* out = open_memstream(&text, &size);
  ASSERT_NE(out, nullptr);
  WriteProjectInfoText(project, info, out);
  std::fclose(out);
  const std::string printed(text, size);
  std::free(text);
  EXPECT_EQ(printed.rfind("project   " + project_options.project_dir.string() + "\n", 0), 0u);
  EXPECT_NE(printed.find("memory    budget 1.07 GB (--memory-budget"), std::string::npos) << printed;
  std::error_code error;
  fs::remove_all(cache, error);
}

}  // namespace
}  // namespace vdtm
