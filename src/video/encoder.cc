#include "video/encoder.h"

#include <cstdio>
#include <fstream>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/format.h"
#include "core/run_program.h"
#include "core/text.h"

namespace vdtm {
namespace {

std::string Tail(const std::filesystem::path& log, size_t max_chars) {
  std::ifstream in(log, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  std::string s = text.str();
  if (s.size() > max_chars) s = "..." + s.substr(s.size() - max_chars);
  return s;
}

std::string Number(double value) { return Format("%.6g", value); }

void Encode(const std::vector<std::string>& args_before_output, const std::filesystem::path& output,
            const EncodeOptions& options) {
  std::string why;
  if (!options.Validate(&why)) throw InputError(output.string(), why);
  AtomicOutput atomic(output);
  std::vector<std::string> args = args_before_output;
  args.push_back(atomic.temp_path().string());
  // The log sits beside the temporary and goes with it; its tail is the reason of a failure.
  const std::filesystem::path log = atomic.temp_path().string() + ".log";
  const int status = RunProgram(options.ffmpeg, args, log);
  const std::string said = OneLine(Tail(log, 600));
  std::error_code ignored;
  std::filesystem::remove(log, ignored);
  if (status != 0) {
    throw InputError(output.string(),
                     status < 0 ? "cannot run '" + options.ffmpeg + "' (is ffmpeg installed?)"
                                : "ffmpeg failed (exit " + std::to_string(status) + "): " +
                                      (said.empty() ? "it printed no reason" : said));
  }
  // At -loglevel error ffmpeg prints only errors, and exits 0 after some of them: a full disk
  // while writing the trailer ("Error writing trailer ...: No space left on device") left a
  // truncated video behind.
  if (!said.empty()) throw InputError(output.string(), "ffmpeg reported an error: " + said);
  atomic.Commit();
}

}  // namespace

bool EncodeOptions::Validate(std::string* why) const {
  if (!(fps > 0.0 && fps <= 240.0)) {
    *why = "--fps must be in (0, 240], got " + Number(fps);
    return false;
  }
  if (crf < 0 || crf > 51) {
    *why = "crf must be in 0..51";
    return false;
  }
  return true;
}

void EncodeMp4(const std::string& pattern, const std::filesystem::path& output,
               const EncodeOptions& options) {
  // pad to even sizes: yuv420p needs them.
  Encode({"-y", "-hide_banner", "-loglevel", "error", "-framerate", Number(options.fps),
          "-start_number", "0", "-i", pattern, "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2",
          "-c:v", "libx264", "-preset", "medium", "-crf", std::to_string(options.crf),
          "-pix_fmt", "yuv420p", "-movflags", "+faststart", "-f", "mp4"},
         output, options);
}

void EncodeGif(const std::string& pattern, const std::filesystem::path& output,
               const EncodeOptions& options) {
  Encode({"-y", "-hide_banner", "-loglevel", "error", "-framerate", Number(options.fps),
          "-start_number", "0", "-i", pattern, "-vf",
          "fps=15,scale='min(480,iw)':-2:flags=lanczos,split[a][b];[a]palettegen[p];[b][p]paletteuse",
          "-loop", "0", "-f", "gif"},
         output, options);
}

}  // namespace vdtm
