// pipelines/slurm_flyaround.sh on a live Slurm: a private one-node cluster on this machine
// (tests/slurm/one_node_cluster.sh: munged, slurmctld, slurmd, all in a temporary folder) runs the
// preparation job, the job array of shards and the encode job on sample_project. Slow (a cluster
// start and jobs scheduled in turn), so labelled `slow`: the Release run only.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <unistd.h>

#include "test_util.h"

namespace vdtm {
namespace {

namespace fs = std::filesystem;
using test_util::CommandResult;
using test_util::FrameName;
using test_util::Quote;
using test_util::ReadText;
using test_util::RunCommand;

constexpr int kFrames = 8;
constexpr int kShards = 4;
const char* const kFlyaroundOptions = " -- --frames 8 --size 160x120";

fs::path ClusterScript() { return fs::path(VDTM_SOURCE_DIR) / "tests" / "slurm" / "one_node_cluster.sh"; }
fs::path SampleProject() { return fs::path(VDTM_SOURCE_DIR) / "sample_project"; }

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// The one-node cluster for as long as the object lives: started in `dir` (which must not exist),
// stopped (jobs cancelled, daemons stopped by their pids, `dir` removed) by the destructor. The
// script's watchdog stops it too when this process dies without running destructors.
class OneNodeCluster {
 public:
  // Empty when munge and Slurm are installed, else what is missing.
  static std::string Missing() {
    const CommandResult check = RunCommand("bash " + Quote(ClusterScript()) + " check");
    return check.exit_code == 0 ? "" : check.out + check.err;
  }

  explicit OneNodeCluster(fs::path dir) : dir_(std::move(dir)) {
    // Only this cluster: no options or job context from a Slurm this process may run under.
    std::vector<std::string> inherited;
    for (char** entry = environ; *entry != nullptr; ++entry) {
      const std::string name = std::string(*entry).substr(0, std::string(*entry).find('='));
      if (name.rfind("SLURM_", 0) == 0 || name.rfind("SBATCH_", 0) == 0) inherited.push_back(name);
    }
    for (const std::string& name : inherited) ::unsetenv(name.c_str());
    const CommandResult start = RunCommand("bash " + Quote(ClusterScript()) + " start " + Quote(dir_) + " " +
                                           std::to_string(::getpid()));
    started_ = start.exit_code == 0;
    log_ = start.out + start.err;
    if (started_) ::setenv("SLURM_CONF", (dir_ / "slurm.conf").c_str(), 1);
  }
  ~OneNodeCluster() {
    const CommandResult stop = RunCommand("bash " + Quote(ClusterScript()) + " stop " + Quote(dir_));
    if (stop.exit_code != 0) std::fprintf(stderr, "stopping the cluster failed: %s%s", stop.out.c_str(), stop.err.c_str());
    ::unsetenv("SLURM_CONF");
  }
  OneNodeCluster(const OneNodeCluster&) = delete;
  OneNodeCluster& operator=(const OneNodeCluster&) = delete;

  bool started() const { return started_; }
  const std::string& log() const { return log_; }

 private:
  fs::path dir_;
  bool started_ = false;
  std::string log_;
};

// One cluster and one single-process reference render for the suite.
class SlurmFlyaround : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    missing_ = new std::string(OneNodeCluster::Missing());
    if (!missing_->empty()) return;
    dir_ = new test_util::TempDir("slurm");
    cluster_ = new OneNodeCluster(dir_->path() / "cluster");
    std::printf("%s", cluster_->log().c_str());
    const auto start = std::chrono::steady_clock::now();
    reference_ = new CommandResult(RunCommand(test_util::Vdtm() + " flyaround " + Quote(SampleProject()) + " -o " +
                                              Quote(Out("single.mp4")) + " --cache " + Quote(Out("single_sources")) +
                                              " --frames 8 --size 160x120"));
    single_seconds_ = SecondsSince(start);
    std::printf("one process: %.2f s (%s)\n", single_seconds_, reference_->out.c_str());
  }
  static void TearDownTestSuite() {
    delete cluster_;  // before the folder it lives in
    cluster_ = nullptr;
    delete dir_;
    dir_ = nullptr;
    delete reference_;
    reference_ = nullptr;
    delete missing_;
    missing_ = nullptr;
  }
  void SetUp() override {
    if (!missing_->empty()) GTEST_SKIP() << "Slurm cannot run here: " << *missing_;
    ASSERT_TRUE(cluster_->started()) << "the one-node cluster did not start:\n" << cluster_->log();
    ASSERT_EQ(reference_->exit_code, 0) << reference_->err;
  }

  static fs::path Out(const std::string& name) { return dir_->path() / name; }

  // slurm_flyaround.sh PROJECT OUT --shards 4 --wait, bounded by `timeout` so a job that never
  // ends fails the test instead of hanging it.
  static CommandResult Submit(const fs::path& video) {
    return RunCommand("VDTM=" + test_util::Vdtm() + " timeout 90 bash " +
                      Quote(fs::path(VDTM_SOURCE_DIR) / "pipelines" / "slurm_flyaround.sh") + " " +
                      Quote(SampleProject()) + " " + Quote(video) + " --shards " + std::to_string(kShards) +
                      " --wait --poll 0.5" + kFlyaroundOptions);
  }

  // `scontrol show job` of one job (every task of an array), one line each.
  static std::string JobRecord(const std::string& id) { return RunCommand("scontrol show job -o " + id).out; }

  static std::string Field(const std::string& record, const std::string& key) {
    std::smatch match;
    const std::regex pattern("(^| )" + key + "=([^ ]*)");
    return std::regex_search(record, match, pattern) ? match[2].str() : "";
  }

  // The ids the script saved: prepare, shard (the array) and encode.
  static std::string JobId(const fs::path& video, const std::string& name) {
    std::smatch match;
    const std::string jobs = ReadText(video.parent_path() / (video.stem().string() + "_slurm_logs") / "jobs");
    return std::regex_search(jobs, match, std::regex("(^|\n)" + name + " ([0-9]+)")) ? match[2].str() : "";
  }

  static fs::path Log(const fs::path& video, const std::string& name) {
    return video.parent_path() / (video.stem().string() + "_slurm_logs") / (name + ".log");
  }

  static inline std::string* missing_ = nullptr;
  static inline test_util::TempDir* dir_ = nullptr;
  static inline OneNodeCluster* cluster_ = nullptr;
  static inline CommandResult* reference_ = nullptr;
  static inline double single_seconds_ = 0.0;
};

TEST_F(SlurmFlyaround, ShardsMatchASingleProcessAfterOnePreparation) {
  const fs::path video = Out("cluster.mp4");
  const auto start = std::chrono::steady_clock::now();
  const CommandResult run = Submit(video);
  const double slurm_seconds = SecondsSince(start);
  std::printf("%s%s", run.out.c_str(), run.err.c_str());
  ASSERT_EQ(run.exit_code, 0) << run.out << run.err;
  EXPECT_NE(run.out.find("slurm_flyaround: done: " + video.string()), std::string::npos) << run.out;

  // --status reads the same jobs back later.
  const CommandResult status = RunCommand("bash " + Quote(fs::path(VDTM_SOURCE_DIR) / "pipelines" / "slurm_flyaround.sh") +
                                          " --status " + Quote(video));
  EXPECT_EQ(status.exit_code, 0) << status.out << status.err;
  EXPECT_NE(status.out.find("  encode   -      COMPLETED"), std::string::npos) << status.out;

  EXPECT_EQ(test_util::VideoFrameCount(video), kFrames);
  for (int i = 0; i < kFrames; ++i) {
    const std::string name = FrameName(i);
    EXPECT_EQ(ReadText(Out("cluster_frames") / name), ReadText(Out("single_frames") / name)) << name;
  }

  // The preparation ran first and alone filled the cache; every shard started after it ended and
  // read every photo from that cache.
  const std::string prepare = JobRecord(JobId(video, "prepare"));
  EXPECT_EQ(Field(prepare, "JobState"), "COMPLETED") << prepare;
  EXPECT_NE(ReadText(Log(video, "prepare")).find("24 prepared"), std::string::npos) << ReadText(Log(video, "prepare"));
  const std::string shards = JobRecord(JobId(video, "shard"));
  std::printf("wall time: slurm %.2f s for %d shards (submit to encoded) vs one process %.2f s\n", slurm_seconds,
              kShards, single_seconds_);
  int shard_records = 0;
  std::istringstream lines(shards);
  for (std::string line; std::getline(lines, line);) {
    ++shard_records;
    EXPECT_EQ(Field(line, "JobState"), "COMPLETED") << line;
    EXPECT_LE(Field(prepare, "EndTime"), Field(line, "StartTime")) << line;  // ISO times sort as text
    const std::string task = Field(line, "ArrayTaskId");
    const std::string log = ReadText(Log(video, "shard_" + task));
    EXPECT_NE(log.find("0 prepared (0.0 MP) and "), std::string::npos) << log;
    EXPECT_NE(log.find(" from the cache " + Out("cluster_sources").string()), std::string::npos) << log;
    std::smatch total;
    const bool timed = std::regex_search(log, total, std::regex("frames rendered .* total ([0-9.]+) s"));
    std::printf("shard %s: job %s, %s, %s to %s, %s s in vdtm\n", task.c_str(), Field(line, "JobId").c_str(),
                Field(line, "JobState").c_str(), Field(line, "StartTime").c_str(), Field(line, "EndTime").c_str(),
                timed ? total[1].str().c_str() : "?");
  }
  EXPECT_EQ(shard_records, kShards) << shards;
  const std::string encode = JobRecord(JobId(video, "encode"));
  EXPECT_EQ(Field(encode, "JobState"), "COMPLETED") << encode;
  EXPECT_NE(ReadText(Log(video, "encode")).find("0 frames rendered (8 already there)"), std::string::npos)
      << ReadText(Log(video, "encode"));
}

// A shard that fails: its task's exit code fails the array, the encode job is cancelled instead of
// encoding a video with missing frames, --wait names the shard and shows its log. Re-submitting
// the same command after the cause is gone renders only what is missing.
TEST_F(SlurmFlyaround, AFailedShardCancelsTheEncodeAndResubmissionKeepsFrames) {
  const fs::path video = Out("failing.mp4");
  const fs::path frames = Out("failing_frames");
  // Shard 1 of 4 renders frames 1 and 5; a folder where frame 5 goes cannot be replaced.
  fs::create_directories(frames / FrameName(5));
  const CommandResult failed = Submit(video);
  std::printf("%s%s", failed.out.c_str(), failed.err.c_str());
  EXPECT_EQ(failed.exit_code, 1) << failed.out << failed.err;
  EXPECT_NE(failed.err.find("slurm_flyaround: error: shard 1 FAILED (exit 1:0)"), std::string::npos) << failed.err;
  EXPECT_NE(failed.err.find(FrameName(5)), std::string::npos) << failed.err;  // the shard's log, quoted
  EXPECT_NE(failed.err.find("slurm_flyaround: encode did not run"), std::string::npos) << failed.err;
  EXPECT_EQ(Field(JobRecord(JobId(video, "encode")), "JobState"), "CANCELLED");
  EXPECT_FALSE(fs::exists(video));

  std::vector<fs::file_time_type> finished(kFrames);
  for (int i = 0; i < kFrames; ++i) {
    if (i == 5) continue;
    ASSERT_TRUE(fs::is_regular_file(frames / FrameName(i))) << FrameName(i);
    finished[i] = fs::last_write_time(frames / FrameName(i));
  }
  fs::remove(frames / FrameName(5));
  const CommandResult resumed = Submit(video);
  std::printf("%s%s", resumed.out.c_str(), resumed.err.c_str());
  ASSERT_EQ(resumed.exit_code, 0) << resumed.out << resumed.err;
  EXPECT_EQ(test_util::VideoFrameCount(video), kFrames);
  for (int i = 0; i < kFrames; ++i) {
    if (i != 5) {
      EXPECT_EQ(fs::last_write_time(frames / FrameName(i)), finished[i]) << FrameName(i) << " rendered again";
    }
    EXPECT_EQ(ReadText(frames / FrameName(i)), ReadText(Out("single_frames") / FrameName(i))) << FrameName(i);
  }
  EXPECT_NE(ReadText(Log(video, "shard_1")).find("1 frames rendered (1 already there)"), std::string::npos)
      << ReadText(Log(video, "shard_1"));
}

}  // namespace
}  // namespace vdtm
