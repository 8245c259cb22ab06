// `vdtm flyaround` end to end on a small synthetic capture: frame count of the video (ffprobe),
// resuming after an interrupted run, sharded renders byte-identical to a single process, and
// refusing to mix frames of different settings.
#include <filesystem>

#include <gtest/gtest.h>

#include "geometry/mesh.h"
#include "importers/project.h"
#include "path/auto_path.h"
#include "render/render_options.h"
#include "video/flyaround.h"
#include "test_util.h"

namespace vdtm {
namespace {

namespace fs = std::filesystem;
using test_util::FrameName;
using test_util::Quote;
using test_util::ReadText;
using test_util::RunCommand;
using test_util::Vdtm;

class Flyaround : public test_util::CaptureSuite<Flyaround> {
 public:
  static constexpr const char* kTag = "flyaround";

 protected:
  static std::string Fly(const fs::path& video, const std::string& extra) {
    return Vdtm() + " flyaround " + Quote(Project()) + " -o " + Quote(video) +
           " --frames 6 --size 96x64 " + extra;
  }
};

TEST_F(Flyaround, VideoHasTheRequestedFrames) {
  const fs::path video = Out("full.mp4");
  const auto run = RunCommand(Fly(video, "--gif"));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  ASSERT_TRUE(fs::exists(video));
  EXPECT_TRUE(fs::exists(Out("full.gif")));
  for (int i = 0; i < 6; ++i) {
    EXPECT_TRUE(fs::exists(Out("full_frames") / FrameName(i)));
  }
  const auto probe = RunCommand("ffprobe -v error -count_frames -select_streams v:0 -show_entries "
                                "stream=nb_read_frames,codec_name,pix_fmt -of csv=p=0 " + Quote(video));
  ASSERT_EQ(probe.exit_code, 0) << probe.err;
  EXPECT_EQ(probe.out, "h264,yuv420p,6\n");
  // No temporaries are left behind.
  for (const auto& entry : fs::directory_iterator(Out("full_frames"))) {
    EXPECT_EQ(entry.path().string().find(".tmp-"), std::string::npos) << entry.path();
  }
}

// The library renders a fly-around without the command: the same frames, byte for byte, as
// `vdtm flyaround` writes with the same settings, and a second call finds them complete.
TEST_F(Flyaround, LibraryRendersTheCommandsFrames) {
  ASSERT_EQ(RunCommand(Fly(Out("command.mp4"), "-q --no-encode")).exit_code, 0);
  ProjectOptions project_options;
  project_options.project_dir = Project();
  const vdtm::Project project = LoadProject(project_options);
  ASSERT_TRUE(project.mesh.has_value());
  FlyaroundOptions options;
  options.frames = 6;
  options.width = 96;
  options.height = 64;
  options.frames_dir = Out("library_frames");
  options.render.environment = true;  // the command's default --background environment
  options.background.kind = Background::Kind::kEnvironment;
  std::string description;
  const std::unique_ptr<CameraPath> path = MakeNamedPath(
      "auto", project.model, ComputeBoundingBox(*project.mesh), &options.path_identity, &description);
  const FlyaroundFrames frames = RenderFlyaroundFrames(project, *path, options, nullptr);
  EXPECT_EQ(frames.selected, 6u);
  EXPECT_EQ(frames.rendered, 6u);
  EXPECT_EQ(frames.missing, 0);
  EXPECT_EQ(frames.prepared.names.size(), project.model.images.size());
  for (int i = 0; i < 6; ++i) {
    const std::string library = ReadText(Out("library_frames") / FrameName(i));
    ASSERT_FALSE(library.empty()) << FrameName(i);
    EXPECT_EQ(library, ReadText(Out("command_frames") / FrameName(i))) << FrameName(i);
  }
  const FlyaroundFrames again = RenderFlyaroundFrames(project, *path, options, nullptr);
  EXPECT_EQ(again.selected, 6u);
  EXPECT_EQ(again.rendered, 0u);
  EXPECT_EQ(again.missing, 0);
}

TEST_F(Flyaround, ResumesAnInterruptedRender) {
  const fs::path whole = Out("whole.mp4");
  ASSERT_EQ(RunCommand(Fly(whole, "-q")).exit_code, 0);
  // An interrupted run: only frames 0..2 exist, and a stray temporary from the kill.
  const fs::path video = Out("resumed.mp4");
  ASSERT_EQ(RunCommand(Fly(video, "-q --frames-range 0:3")).exit_code, 0);
  EXPECT_FALSE(fs::exists(video));  // incomplete: not encoded
  std::ofstream(Out("resumed_frames") / "frame_00003.tmp-999-0.png") << "half a frame";
  const auto resumed = RunCommand(Fly(video, ""));
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_NE(resumed.out.find("3 frames rendered (3 already there)"), std::string::npos) << resumed.out;
  EXPECT_TRUE(fs::exists(video));
  for (int i = 0; i < 6; ++i) {
    const std::string name = FrameName(i);
    EXPECT_EQ(ReadText(Out("resumed_frames") / name), ReadText(Out("whole_frames") / name)) << name;
  }
}

TEST_F(Flyaround, ShardsMatchASingleProcess) {
  const fs::path single = Out("single.mp4");
  ASSERT_EQ(RunCommand(Fly(single, "-q")).exit_code, 0);
  const fs::path sharded = Out("sharded.mp4");
  ASSERT_EQ(RunCommand(Fly(sharded, "-q --shard 0/2")).exit_code, 0);
  EXPECT_FALSE(fs::exists(sharded));
  ASSERT_EQ(RunCommand(Fly(sharded, "-q --shard 1/2")).exit_code, 0);
  EXPECT_TRUE(fs::exists(sharded));  // the shard that completes the path encodes it
  for (int i = 0; i < 6; ++i) {
    const std::string name = FrameName(i);
    EXPECT_EQ(ReadText(Out("sharded_frames") / name), ReadText(Out("single_frames") / name)) << name;
  }
}

// The refusal of a frames folder whose manifest differs in `entry` ("settings" or "inputs").
std::string ManifestRefusal(const fs::path& frames_dir, const std::string& what, const std::string& entry) {
  return "vdtm: error: " + (frames_dir / "flyaround.json").string() +
         ": the frames in this folder were rendered " + what + " (" + entry +
         " differs); use --overwrite to replace them, or another --frames-dir\n";
}

TEST_F(Flyaround, RefusesToMixSettings) {
  const fs::path video = Out("mixed.mp4");
  ASSERT_EQ(RunCommand(Fly(video, "-q --frames-range 0:2")).exit_code, 0);
  const auto other = RunCommand(Fly(video, "-q -k 2"));
  EXPECT_EQ(other.exit_code, 1);
  EXPECT_EQ(other.err, ManifestRefusal(Out("mixed_frames"), "with other settings", "k"));
}

TEST_F(Flyaround, RefusesFramesOfOtherInputs) {
  // Same settings, another model (a copy of the project, times kept, with one edited file).
  const fs::path video = Out("shared.mp4");
  ASSERT_EQ(RunCommand(Fly(video, "-q --frames-range 0:2")).exit_code, 0);
  const fs::path other = Out("other_capture");
  ASSERT_EQ(RunCommand("cp -a " + Quote(Project()) + " " + Quote(other)).exit_code, 0);
  std::ofstream(other / "sparse" / "0" / "cameras.txt", std::ios::app) << "# edited\n";
  const auto run = RunCommand(Vdtm() + " flyaround " + Quote(other) + " -o " + Quote(video) +
                              " --frames 6 --size 96x64 -q");
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_EQ(run.err, ManifestRefusal(Out("shared_frames"), "from other inputs", "inputs.model"));
}

TEST_F(Flyaround, CheaperModesAreSettingsToo) {
  // Each cheaper mode (issue 6) changes the pixels, so it must not join frames rendered without
  // it; the automatic pre-selection cap is recorded resolved, so naming it is the same setting.
  const fs::path video = Out("modes.mp4");
  ASSERT_EQ(RunCommand(Fly(video, "-q --frames-range 0:2")).exit_code, 0);
  for (const char* flags : {"--weights vertex", "--weights subdivided --subdivide 2",
                            "--preselect 3", "--supersample 2"}) {
    EXPECT_EQ(RunCommand(Fly(video, std::string("-q --frames-range 0:2 ") + flags)).exit_code, 1)
        << flags;
  }
  const std::string cap = std::to_string(RenderOptions{}.PreselectCap());
  EXPECT_EQ(RunCommand(Fly(video, "-q --frames-range 0:2 --preselect " + cap)).exit_code, 0);
}

TEST_F(Flyaround, BadFlagsAreRefused) {
  EXPECT_EQ(RunCommand(Fly(Out("x.mp4"), "--shard 2/2")).err,
            "vdtm: error: --shard: expected I/N with 0 <= I < N, got '2/2'\n");
  EXPECT_EQ(RunCommand(Fly(Out("x.mp4"), "--frames-range 4:9")).err,
            "vdtm: error: --frames-range: frame range 4:9 is not inside 0:6\n");
  EXPECT_EQ(RunCommand(Fly(Out("x.mp4"), "--path spiral")).err,
            "vdtm: error: --path: expected auto, orbit, photos or a keyframe FILE.json, got 'spiral'\n");
}

TEST_F(Flyaround, PhotosPathAndKeyframeFile) {
  ASSERT_EQ(RunCommand(Fly(Out("photos.mp4"), "-q --path photos")).exit_code, 0);
  EXPECT_TRUE(fs::exists(Out("photos.mp4")));
  const fs::path keys = Out("keys.json");
  std::ofstream(keys) << R"({"keyframes": [{"position": [0, -30, 6], "look_at": [0, 0, 3]},
                                           {"position": [20, -25, 8], "look_at": [0, 0, 3]}]})";
  const auto run = RunCommand(Fly(Out("keys.mp4"), "-q --path " + Quote(keys)));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_TRUE(fs::exists(Out("keys.mp4")));
}

TEST_F(Flyaround, ShardedPipelineScriptMatchesASingleProcess) {
  if (std::system("command -v parallel >/dev/null 2>&1") != 0) {
    GTEST_SKIP() << "GNU parallel is not installed (cmake/setup.sh installs it)";
  }
  const fs::path single = Out("script_single.mp4");
  ASSERT_EQ(RunCommand(Fly(single, "-q")).exit_code, 0);
  const fs::path video = Out("script.mp4");
  const auto run = RunCommand("VDTM=" + Vdtm() + " bash " +
                              Quote(fs::path(VDTM_SOURCE_DIR) / "pipelines" / "render_sharded.sh") + " " +
                              Quote(Project()) + " " + Quote(video) +
                              " --shards 2 -- --frames 6 --size 96x64");
  ASSERT_EQ(run.exit_code, 0) << run.out << run.err;
  EXPECT_NE(run.out.find("render_sharded: 2 shards rendered"), std::string::npos) << run.out;
  // The photos were prepared once, before the shards, into the cache beside the video.
  EXPECT_NE(run.out.find("render_sharded: photos prepared into "), std::string::npos) << run.out;
  size_t prepared = 0;
  for (const auto& entry : fs::directory_iterator(Out("script_sources"))) {
    prepared += entry.path().extension() == ".vdtmsrc";
  }
  EXPECT_GT(prepared, 0u);
  ASSERT_TRUE(fs::exists(video));
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(ReadText(Out("script_frames") / FrameName(i)), ReadText(Out("script_single_frames") / FrameName(i)));
  }
}

}  // namespace
}  // namespace vdtm
