// Issue 15, as a careless or hostile user would try it on a small synthetic capture: outputs never
// land on inputs, write errors fail loudly and leave what was there, resume reuses only frames it
// verified, `info` says what render would trip over, and no absurd value is taken.
// A full disk is simulated with `ulimit -f` (writes past the limit fail with EFBIG, as a full disk
// fails with ENOSPC; vdtm ignores SIGXFSZ so the write returns the error instead of killing it).
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <unistd.h>

#include "test_util.h"

namespace vdtm {
namespace {

namespace fs = std::filesystem;
using test_util::Quote;
using test_util::ReadText;
using test_util::RunCommand;
using test_util::Vdtm;

const char* kNever = "; vdtm never writes into its inputs\n";

class OutputSafety : public test_util::CaptureSuite<OutputSafety> {
 public:
  static constexpr const char* kTag = "output_safety";

 protected:
  static fs::path P() { return Project(); }
  static fs::path Photo() { return P() / "images" / "photo_01.png"; }
  static std::string Render(const std::string& extra) {
    return Vdtm() + " render " + Quote(P()) + " --view photo_01.png " + extra;
  }
  static std::string Fly(const std::string& extra) {
    return Vdtm() + " flyaround " + Quote(P()) + " --frames 4 --size 64x48 -q " + extra;
  }
  // A copy of the capture (times kept) to break.
  static fs::path Copy(const std::string& name) {
    const fs::path copy = Out(name);
    fs::remove_all(copy);
    EXPECT_EQ(RunCommand("cp -a " + Quote(P()) + " " + Quote(copy)).exit_code, 0);
    return copy;
  }
  // Fills the cache with the capture's prepared sources, so that a "full disk" run meets it
  // only at its output: with an empty cache the first write to fail is a prepared source's.
  static void PrepareSources() {
    ASSERT_EQ(RunCommand(Vdtm() + " prepare " + Quote(P())).exit_code, 0);
  }
  // Runs `command` with files limited to `kib` KiB: the disk is "full" beyond that.
  static test_util::CommandResult WithFullDisk(const std::string& command, int kib) {
    // (double quotes outside: `command` quotes its paths with single quotes)
    return RunCommand("bash -c \"ulimit -f " + std::to_string(kib) + "; exec " + command + "\"");
  }
};

// ---- 1. outputs never land on inputs ----

TEST_F(OutputSafety, RenderOntoAPhotoIsRefusedAndThePhotoKept) {
  const std::string before = ReadText(Photo());
  const auto run = RunCommand(Render("-o " + Quote(Photo())));
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_EQ(run.err, "vdtm: error: " + Photo().string() + ": -o lies inside the photos folder " +
                         (P() / "images").string() + kNever);
  EXPECT_EQ(ReadText(Photo()), before);
}

TEST_F(OutputSafety, DotDotAndSymlinksAreResolved) {
  fs::create_directories(Out("elsewhere"));
  const fs::path dotdot = Out("elsewhere") / ".." / "capture" / "images" / "." / "photo_01.png";
  const auto run = RunCommand(Render("-o " + Quote(dotdot)));
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_EQ(run.err, "vdtm: error: " + dotdot.string() + ": -o lies inside the photos folder " +
                         (P() / "images").string() + " (it resolves to " + Photo().string() + ")" +
                         kNever);
  fs::create_directory_symlink(P() / "images", Out("pics"));
  const auto link = RunCommand(Render("-o " + Quote(Out("pics") / "photo_01.png")));
  EXPECT_EQ(link.exit_code, 1);
  EXPECT_NE(link.err.find("-o lies inside the photos folder"), std::string::npos) << link.err;
}

TEST_F(OutputSafety, LayersIntoThePhotosFolderAreRefused) {
  const auto run = RunCommand(Render("-o " + Quote(Out("v.png")) + " --layers " + Quote(P() / "images")));
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_EQ(run.err, "vdtm: error: " + (P() / "images").string() + ": --layers is the photos folder " +
                         (P() / "images").string() + kNever);
  EXPECT_FALSE(fs::exists(Out("v.png"))) << "refused before rendering";
}

TEST_F(OutputSafety, OutputsMayNotLandAmongEachOther) {
  fs::create_directories(Out("layers"));
  const fs::path holes = Out("layers") / "holes.png";
  const auto render = RunCommand(Render("-o " + Quote(holes) + " --layers " + Quote(Out("layers"))));
  EXPECT_EQ(render.exit_code, 1);
  EXPECT_EQ(render.err, "vdtm: error: " + holes.string() + ": -o lies inside the --layers folder " +
                            Out("layers").string() + ", whose files the command writes\n");
  const auto refine = RunCommand(Vdtm() + " refine " + Quote(P()) + " -o " + Quote(Out("refined")) +
                                 " --json " + Quote(Out("refined") / "images.txt"));
  EXPECT_EQ(refine.exit_code, 1);
  EXPECT_EQ(refine.err, "vdtm: error: " + (Out("refined") / "images.txt").string() +
                            ": --json lies inside the -o folder " + Out("refined").string() +
                            ", whose files the command writes\n");
}

TEST_F(OutputSafety, ProxyOntoTheModelOrAPhotoIsRefused) {
  const fs::path images_txt = P() / "sparse" / "0" / "images.txt";
  const std::string before = ReadText(images_txt);
  const auto model = RunCommand(Vdtm() + " proxy " + Quote(P()) + " -o " + Quote(images_txt));
  EXPECT_EQ(model.exit_code, 1);
  EXPECT_EQ(model.err, "vdtm: error: " + images_txt.string() + ": -o lies inside the model folder " +
                           (P() / "sparse" / "0").string() + kNever);
  EXPECT_EQ(ReadText(images_txt), before);
  const auto overlay = RunCommand(Vdtm() + " proxy " + Quote(P()) + " -o " + Quote(Out("p.ply")) +
                                  " --overlay " + Quote(Photo()));
  EXPECT_EQ(overlay.exit_code, 1);
  EXPECT_EQ(overlay.err, "vdtm: error: " + Photo().string() + ": --overlay lies inside the photos folder " +
                             (P() / "images").string() + kNever);
  const auto same = RunCommand(Vdtm() + " proxy " + Quote(P()) + " -o " + Quote(Out("p.ply")) +
                               " --overlay " + Quote(Out("p.ply")));
  EXPECT_EQ(same.exit_code, 1);
  EXPECT_EQ(same.err, "vdtm: error: " + Out("p.ply").string() + ": --overlay names the same file as -o\n");
}

TEST_F(OutputSafety, ADeviceIsNeverReplaced) {
  const auto run = RunCommand(Vdtm() + " proxy " + Quote(P()) + " -o /dev/full");
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_EQ(run.err, "vdtm: error: /dev/full: is a character device, not a regular file; vdtm "
                     "replaces only regular files\n");
  EXPECT_EQ(RunCommand("test -c /dev/full").exit_code, 0);
  const auto folder = RunCommand(Render("-o " + Quote(Dir())));
  EXPECT_EQ(folder.exit_code, 1);
  EXPECT_EQ(folder.err, "vdtm: error: " + Dir().string() +
                            ": is a folder, not a regular file; vdtm replaces only regular files\n");
}

TEST_F(OutputSafety, RefineJsonOntoTheModelIsRefused) {
  const fs::path images_txt = P() / "sparse" / "0" / "images.txt";
  const auto run = RunCommand(Vdtm() + " refine " + Quote(P()) + " -o " + Quote(Out("refined")) +
                              " --json " + Quote(images_txt));
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_EQ(run.err, "vdtm: error: " + images_txt.string() + ": --json lies inside the model folder " +
                         (P() / "sparse" / "0").string() + kNever);
  const auto mesh = RunCommand(Vdtm() + " refine " + Quote(P()) + " -o " + Quote(Out("refined")) +
                               " --json " + Quote(P() / "proxy.ply"));
  EXPECT_EQ(mesh.exit_code, 1);
  EXPECT_EQ(mesh.err, "vdtm: error: " + (P() / "proxy.ply").string() + ": --json is the mesh file " +
                          (P() / "proxy.ply").string() + kNever);
}

TEST_F(OutputSafety, FlyaroundEvalAndBenchOutputsIntoInputsAreRefused) {
  const auto video = RunCommand(Fly("-o " + Quote(Photo())));
  EXPECT_EQ(video.exit_code, 1);
  EXPECT_EQ(video.err, "vdtm: error: " + Photo().string() + ": -o lies inside the photos folder " +
                           (P() / "images").string() + kNever);
  const auto frames = RunCommand(Fly("-o " + Quote(Out("f.mp4")) + " --frames-dir " + Quote(P() / "masks")));
  EXPECT_EQ(frames.exit_code, 1);
  EXPECT_EQ(frames.err, "vdtm: error: " + (P() / "masks").string() + ": --frames-dir is the masks folder " +
                            (P() / "masks").string() + kNever);
  const auto eval = RunCommand(Vdtm() + " eval " + Quote(P()) + " --leave-one-out -o " +
                               Quote(P() / "sparse" / "0" / "report"));
  EXPECT_EQ(eval.exit_code, 1);
  EXPECT_EQ(eval.err, "vdtm: error: " + (P() / "sparse" / "0" / "report").string() +
                          ": -o lies inside the model folder " + (P() / "sparse" / "0").string() + kNever);
  EXPECT_FALSE(fs::exists(P() / "sparse" / "0" / "report"));
  const auto bench = RunCommand(Vdtm() + " bench " + Quote(P()) + " -o " + Quote(P() / "images"));
  EXPECT_EQ(bench.exit_code, 1);
  EXPECT_EQ(bench.err, "vdtm: error: " + (P() / "images").string() + ": -o is the photos folder " +
                           (P() / "images").string() + kNever);
}

// ---- 2. write errors fail loudly ----

TEST_F(OutputSafety, FullDiskFailsAndKeepsTheOldOutput) {
  const fs::path out = Out("full_disk.png");
  std::ofstream(out) << "the previous render";
  PrepareSources();
  const auto run = WithFullDisk(Render("-o " + Quote(out)), 4);
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_EQ(run.err, "vdtm: error: " + out.string() + ": cannot write: File too large\n");
  EXPECT_EQ(ReadText(out), "the previous render");
  for (const auto& entry : fs::directory_iterator(Dir())) {
    EXPECT_EQ(entry.path().string().find(".tmp-"), std::string::npos) << entry.path();
  }
}

TEST_F(OutputSafety, FullDiskFailsAFlyaround) {
  PrepareSources();
  const auto run = WithFullDisk(Fly("-o " + Quote(Out("full.mp4"))), 2);
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_EQ(run.err, "vdtm: error: " + (Out("full_frames") / "frame_00000.png").string() +
                         ": cannot write: File too large\n");
  EXPECT_FALSE(fs::exists(Out("full.mp4")));
  EXPECT_FALSE(fs::exists(Out("full_frames") / "frame_00000.png"));
}

TEST_F(OutputSafety, FullDiskWhileEncodingFailsTheVideo) {
  // ffmpeg itself exits 0 after failing to write the trailer; vdtm must not.
  const fs::path video = Out("encode_full.mp4");
  ASSERT_EQ(RunCommand(Fly("-o " + Quote(video) + " --no-encode")).exit_code, 0);
  const auto run = WithFullDisk(Fly("-o " + Quote(video)), 1);
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_EQ(run.err.rfind("vdtm: error: " + video.string() + ": ffmpeg reported an error: ", 0), 0u) << run.err;
  EXPECT_NE(run.err.find("File too large"), std::string::npos) << run.err;
  EXPECT_FALSE(fs::exists(video));
}

TEST_F(OutputSafety, MissingOutputFolderIsNamed) {
  const fs::path out = Out("no_such_folder") / "v.png";
  const auto run = RunCommand(Render("-o " + Quote(out)));
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_EQ(run.err, "vdtm: error: " + out.string() + ": folder " + Out("no_such_folder").string() +
                         " does not exist\n");
}

// Permission problems need a user the kernel checks: as root, run vdtm as nobody.
std::string AsNobody() {
  if (::geteuid() != 0 || RunCommand("command -v setpriv").exit_code != 0) return "";
  return "setpriv --reuid=65534 --regid=65534 --clear-groups ";
}

TEST_F(OutputSafety, PermissionDeniedIsSaidSo) {
  const std::string nobody = AsNobody();
  if (nobody.empty()) GTEST_SKIP() << "needs root and setpriv to act as another user";
  const fs::path locked = Copy("locked_capture");
  ASSERT_EQ(RunCommand("chmod -R a+rX " + Quote(Dir())).exit_code, 0);
  fs::permissions(locked / "images" / "photo_02.png", fs::perms::none);
  const auto photo = RunCommand(nobody + Vdtm() + " info " + Quote(locked));
  EXPECT_EQ(photo.exit_code, 1);
  EXPECT_NE(photo.err.find("vdtm: error: " + (locked / "images" / "photo_02.png").string() +
                           ": cannot read: Permission denied\n"),
            std::string::npos)
      << photo.err;
  fs::permissions(locked / "images" / "photo_02.png", fs::perms::owner_read | fs::perms::others_read);
  fs::permissions(locked / "sparse", fs::perms::owner_all);
  const auto model = RunCommand(nobody + Vdtm() + " info " + Quote(locked));
  EXPECT_EQ(model.exit_code, 1);
  EXPECT_EQ(model.err, "vdtm: error: " + (locked / "sparse" / "0").string() +
                           ": cannot access: Permission denied\n");
  fs::permissions(locked / "sparse", fs::perms::owner_all | fs::perms::others_read | fs::perms::others_exec);
  fs::create_directories(Out("read_only"));
  fs::permissions(Out("read_only"), fs::perms::owner_all | fs::perms::others_read | fs::perms::others_exec);
  // (nobody cannot write the default source cache under root's home: a private one.)
  const auto write =
      RunCommand(nobody + Render("-o " + Quote(Out("read_only") / "v.png") + " --cache none"));
  EXPECT_EQ(write.exit_code, 1);
  EXPECT_EQ(write.err, "vdtm: error: " + (Out("read_only") / "v.png").string() + ": cannot create a file in " +
                           Out("read_only").string() + ": Permission denied\n");
}

// ---- 3. resume verifies what it reuses ----

TEST_F(OutputSafety, ATruncatedFrameIsRenderedAgain) {
  const auto first = RunCommand(Fly("-o " + Quote(Out("resume.mp4"))));
  ASSERT_EQ(first.exit_code, 0) << first.err;
  const fs::path frame = Out("resume_frames") / "frame_00002.png";
  const std::string whole = ReadText(frame);
  test_util::Truncate(frame, 0.5);
  const auto again = RunCommand(Vdtm() + " flyaround " + Quote(P()) + " --frames 4 --size 64x48 -o " +
                                Quote(Out("resume.mp4")));
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_NE(again.out.find("1 frames rendered (3 already there)"), std::string::npos) << again.out;
  EXPECT_EQ(ReadText(frame), whole);
}

TEST_F(OutputSafety, ForeignPngsWithoutAManifestAreRefused) {
  fs::create_directories(Out("foreign"));
  fs::copy_file(Photo(), Out("foreign") / "frame_00000.png");
  const auto run = RunCommand(Fly("-o " + Quote(Out("foreign.mp4")) + " --frames-dir " + Quote(Out("foreign"))));
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_EQ(run.err, "vdtm: error: " + Out("foreign").string() +
                         ": holds PNG files (frame_00000.png, ...) but no flyaround.json, so they "
                         "cannot be verified as frames of this render; use --overwrite to replace "
                         "them, or another --frames-dir\n");
}

TEST_F(OutputSafety, OverwriteNeverMixesInFramesOfTheReplacedRender) {
  const fs::path frames = Out("replaced_frames");
  ASSERT_EQ(RunCommand(Fly("-o " + Quote(Out("replaced.mp4")))).exit_code, 0);
  ASSERT_TRUE(fs::exists(frames / "frame_00003.png"));
  // Other settings, only frames 0 and 1: frames 2 and 3 of the old render must not complete it.
  const auto run = RunCommand(Fly("-o " + Quote(Out("mixed.mp4")) + " --frames-dir " + Quote(frames) +
                                  " --overwrite -k 2 --frames-range 0:2"));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_TRUE(fs::exists(frames / "frame_00001.png"));
  EXPECT_FALSE(fs::exists(frames / "frame_00002.png"));
  EXPECT_FALSE(fs::exists(Out("mixed.mp4")));
}

// ---- 4. info says what render would trip over ----

TEST_F(OutputSafety, InfoDecodesPhotosAndMasks) {
  const fs::path broken = Copy("broken_capture");
  const fs::path photo = broken / "images" / "photo_02.png";
  test_util::Truncate(photo, 0.5);
  // A mask of another size (160x120 photos, a 40x30 mask), made with OpenImageIO's tool.
  fs::path mask;
  for (const auto& entry : fs::directory_iterator(broken / "masks")) mask = entry.path();
  ASSERT_FALSE(mask.empty());
  ASSERT_EQ(RunCommand("oiiotool " + Quote(mask) + " --resize 40x30 -o " + Quote(mask)).exit_code, 0);
  const auto run = RunCommand(Vdtm() + " info " + Quote(broken));
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_NE(run.err.find("vdtm: error: " + photo.string() + ": cannot decode image: "), std::string::npos)
      << run.err;
  EXPECT_NE(run.err.find("vdtm: error: " + mask.string() +
                         ": mask is 40x30; expected the photograph's size 160x120\n"),
            std::string::npos)
      << run.err;
  EXPECT_NE(run.err.find("vdtm: error: 2 problems: the project is not usable\n"), std::string::npos) << run.err;
  const auto json = RunCommand(Vdtm() + " info --json " + Quote(broken));
  EXPECT_EQ(json.exit_code, 1);
  EXPECT_NE(json.out.find("\"usable\": false"), std::string::npos);
}

TEST_F(OutputSafety, InfoRefusesAnEmptyModel) {
  const fs::path empty = Copy("empty_capture");
  for (const char* name : {"cameras.txt", "images.txt", "points3D.txt"}) {
    std::ofstream(empty / "sparse" / "0" / name, std::ios::trunc) << "# empty\n";
  }
  const auto run = RunCommand(Vdtm() + " info " + Quote(empty));
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_EQ(run.err, "vdtm: error: " + (empty / "sparse" / "0").string() +
                         ": the model has no registered images: nothing to render from\n"
                         "vdtm: error: 1 problem: the project is not usable\n");
}

// ---- 5. decoder complaints are errors ----

TEST_F(OutputSafety, ATruncatedPhotoIsNotRendered) {
  const fs::path broken = Copy("truncated_capture");
  const fs::path photo = broken / "images" / "photo_04.png";
  test_util::Truncate(photo, 0.67);
  const auto run = RunCommand(Vdtm() + " render " + Quote(broken) + " --view photo_01.png -o " +
                              Quote(Out("t.png")));
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_NE(run.err.find(photo.string() + ": cannot decode image: "), std::string::npos) << run.err;
  EXPECT_FALSE(fs::exists(Out("t.png")));
}

// ---- 6, 7. absurd values, aborts ----

TEST_F(OutputSafety, NonFiniteNumbersAreRefused) {
  // CLI11's Range lets NaN through (every comparison with it is false); infinities fail the range.
  const auto nan = RunCommand(Render("-o " + Quote(Out("n.png")) + " --scale nan"));
  EXPECT_EQ(nan.exit_code, 105);
  EXPECT_EQ(nan.err, "--scale: expected a finite number, got 'nan'\nRun with --help for more information.\n");
  EXPECT_FALSE(fs::exists(Out("n.png")));
  for (const char* value : {"nan", "inf", "-inf", "1e400", "NaN", "infinity"}) {
    const auto run = RunCommand(Fly("-o " + Quote(Out("n.mp4")) + " --fps " + value));
    EXPECT_EQ(run.exit_code, 105) << value;
    EXPECT_EQ(run.err, std::string("--fps: expected a finite number, got '") + value +
                           "'\nRun with --help for more information.\n");
  }
  const auto eval = RunCommand(Vdtm() + " eval " + Quote(P()) + " --leave-one-out --scale nan -o " +
                               Quote(Out("nan_eval")));
  EXPECT_EQ(eval.exit_code, 105);
  EXPECT_EQ(eval.err, "--scale: expected a finite number, got 'nan'\nRun with --help for more information.\n");
}

TEST_F(OutputSafety, AFrameThatCannotFitInMemoryIsRefusedAtOnce) {
  // 32768x32768 supersampled 4x: 1.6 TB, more than any machine this runs on.
  const auto run = RunCommand(Vdtm() + " flyaround " + Quote(P()) + " -o " + Quote(Out("huge_frames.mp4")) +
                              " --size 32768x32768 --supersample 4");
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_EQ(run.err.rfind("vdtm: error: --size: a 32768x32768 frame supersampled 4x needs about 1649.3 GB "
                          "of memory; this machine has ", 0),
            0u)
      << run.err;
  EXPECT_FALSE(fs::exists(Out("huge_frames_frames")));
}

TEST_F(OutputSafety, PathNumberOutOfRangeNamesTheFile) {
  const fs::path keys = Out("huge.json");
  std::ofstream(keys) << "{\"keyframes\": [\n  {\"position\": [0, -30, 1e400], \"look_at\": [0, 0, 3]},\n"
                         "  {\"position\": [20, -25, 8], \"look_at\": [0, 0, 3]}]}\n";
  const auto run = RunCommand(Fly("-o " + Quote(Out("huge.mp4")) + " --path " + Quote(keys)));
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_EQ(run.err, "vdtm: error: " + keys.string() + ":2: not valid JSON: number overflow parsing '1e400'\n");
}

TEST_F(OutputSafety, CoincidentPointsAreAnInputError) {
  const fs::path flat = Copy("coincident_capture");
  std::ifstream in(flat / "sparse" / "0" / "points3D.txt");
  std::string text, line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') {
      text += line + "\n";
      continue;
    }
    // POINT3D_ID X Y Z ...: every point at (1, 2, 3).
    std::istringstream fields(line);
    std::string id, x, y, z, rest;
    fields >> id >> x >> y >> z;
    std::getline(fields, rest);
    text += id + " 1 2 3" + rest + "\n";
  }
  in.close();
  std::ofstream(flat / "sparse" / "0" / "points3D.txt", std::ios::trunc) << text;
  const auto run = RunCommand(Vdtm() + " proxy " + Quote(flat) + " -o " + Quote(Out("c.ply")));
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_NE(run.err.find("vdtm: error: " + (flat / "sparse" / "0").string() + ": the "), std::string::npos)
      << run.err;
  EXPECT_NE(run.err.find(" 3D points have no spread (98% of them coincide): a proxy needs points "
                         "spread over the scene's surfaces\n"),
            std::string::npos)
      << run.err;
}

TEST_F(OutputSafety, RefineWithoutPointsRefuses) {
  const fs::path bare = Copy("pointless_capture");
  std::ofstream(bare / "sparse" / "0" / "points3D.txt", std::ios::trunc) << "# no points\n";
  const auto run = RunCommand(Vdtm() + " refine " + Quote(bare) + " -o " + Quote(Out("r")));
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_EQ(run.err, "vdtm: error: " + (bare / "sparse" / "0").string() +
                         ": the model has no 3D points seen by two images (0 points in all): refine "
                         "anchors the poses on them, so there is nothing to refine against\n");
  EXPECT_FALSE(fs::exists(Out("r")));
}

}  // namespace
}  // namespace vdtm
