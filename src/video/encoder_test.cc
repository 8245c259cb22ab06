// An encoder failure says why (the tail of ffmpeg's own words) and leaves nothing behind.
#include "video/encoder.h"

#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <unistd.h>

#include "core/error.h"

namespace vdtm {
namespace {

namespace fs = std::filesystem;

class EncoderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("vdtm_encoder_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string ErrorOf(const EncodeOptions& options, const fs::path& output) {
    try {
      EncodeMp4((dir_ / "frame_%05d.png").string(), output, options);
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  }
  fs::path dir_;
};

TEST_F(EncoderTest, FailureQuotesFfmpegAndLeavesNoLog) {
  if (std::system("command -v ffmpeg >/dev/null 2>&1") != 0) GTEST_SKIP() << "no ffmpeg";
  const fs::path video = dir_ / "out.mp4";
  const std::string error = ErrorOf(EncodeOptions{}, video);  // no frames to read
  EXPECT_EQ(error.rfind(video.string() + ": ffmpeg failed (exit ", 0), 0u) << error;
  EXPECT_NE(error.find("frame_%05d.png"), std::string::npos) << "ffmpeg's reason names the input: " << error;
  EXPECT_EQ(error.find('\n'), std::string::npos) << error;
  EXPECT_TRUE(fs::is_empty(dir_)) << "no temporary, no log";
}

TEST_F(EncoderTest, SilentFailureSaysSo) {
  EncodeOptions options;
  options.ffmpeg = "false";  // exits 1 and prints nothing
  const fs::path video = dir_ / "out.mp4";
  EXPECT_EQ(ErrorOf(options, video), video.string() + ": ffmpeg failed (exit 1): it printed no reason");
  EXPECT_TRUE(fs::is_empty(dir_));
}

TEST_F(EncoderTest, AnErrorAfterWhichFfmpegExitsZeroIsAFailure) {
  // ffmpeg exits 0 after "Error writing trailer of out.mp4: No space left on device"; a stand-in
  // that does the same (prints an error, exits 0) must fail the encode.
  const fs::path fake = dir_ / "fake_ffmpeg.sh";
  std::ofstream(fake) << "#!/bin/sh\necho 'Error writing trailer of x.mp4: No space left on device' >&2\nexit 0\n";
  fs::permissions(fake, fs::perms::owner_all);
  EncodeOptions options;
  options.ffmpeg = fake.string();
  const fs::path video = dir_ / "out.mp4";
  EXPECT_EQ(ErrorOf(options, video), video.string() + ": ffmpeg reported an error: Error writing "
                                                      "trailer of x.mp4: No space left on device");
  fs::remove(fake);
  EXPECT_TRUE(fs::is_empty(dir_));
  EXPECT_FALSE(fs::exists(video));
}

TEST_F(EncoderTest, MissingProgramIsNamed) {
  EncodeOptions options;
  options.ffmpeg = "no-such-ffmpeg-binary";
  const fs::path video = dir_ / "out.mp4";
  EXPECT_EQ(ErrorOf(options, video), video.string() + ": cannot run 'no-such-ffmpeg-binary' (is ffmpeg installed?)");
  EXPECT_TRUE(fs::is_empty(dir_));
}

}  // namespace
}  // namespace vdtm
