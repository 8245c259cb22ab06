// Progress of a long job on stderr: a redrawn bar (done/total, rate, ETA) when stderr is a
// terminal, a plain line every `plain_every` items otherwise (logs, CI), nothing when quiet.
#pragma once

#include <chrono>
#include <cstdio>
#include <string>

namespace vdtm {

class Progress {
 public:
  Progress(std::string label, int total, bool quiet, int plain_every = 0);
  // Reports that one more item (of `total`) finished; thread-compatible (call from one thread).
  void Step();
  // Items skipped without work (e.g. frames already on disk): counted as done, not in the rate.
  void Skip(int count);
  void Finish();

 private:
  void Print(bool final_line);

  std::string label_;
  int total_;
  int done_ = 0;
  int worked_ = 0;
  bool quiet_;
  bool terminal_;
  int plain_every_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace vdtm
