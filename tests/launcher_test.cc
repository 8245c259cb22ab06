// `vdtm`, the command users run (src/launcher), starts vdtm-core beside it with malloc's huge
// pages set: arguments, standard streams and the exit code must pass through unchanged, and the
// opt-out and an existing GLIBC_TUNABLES must be kept.
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "test_util.h"

namespace vdtm {
namespace {

using test_util::Quote;
using test_util::RunCommand;

// A copy of the launcher in its own folder, beside a stand-in vdtm-core that prints what it was
// given: its GLIBC_TUNABLES on the first line, then one argument a line; exits with 3.
class Launcher : public ::testing::Test {
 protected:
  void SetUp() override {
    std::filesystem::copy_file(VDTM_EXE, dir_.path() / "vdtm");
    const std::filesystem::path core = dir_.path() / "vdtm-core";
    std::ofstream(core) << "#!/bin/sh\n"
                           "echo \"tunables=${GLIBC_TUNABLES-unset}\"\n"
                           "for a in \"$@\"; do echo \"arg=$a\"; done\n"
                           "echo 'to stderr' >&2\n"
                           "exit 3\n";
    std::filesystem::permissions(core, std::filesystem::perms::owner_all);
  }
  std::string Launch(const std::string& env, const std::string& args) const {
    return env + " " + Quote(dir_.path() / "vdtm") + " " + args;
  }
  test_util::TempDir dir_{"launcher"};
};

TEST_F(Launcher, PassesArgumentsStreamsAndExitCodeAndSetsHugePages) {
  const test_util::CommandResult r =
      RunCommand(Launch("env -u GLIBC_TUNABLES -u VDTM_NO_HUGEPAGES", "render 'a b' --size 64x48"));
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_EQ(r.out,
            "tunables=glibc.malloc.hugetlb=1\narg=render\narg=a b\narg=--size\narg=64x48\n");
  EXPECT_EQ(r.err, "to stderr\n");
}

TEST_F(Launcher, KeepsOtherTunablesAndTheOptOut) {
  test_util::CommandResult r =
      RunCommand(Launch("env -u VDTM_NO_HUGEPAGES GLIBC_TUNABLES=glibc.malloc.check=0", "info"));
  EXPECT_EQ(r.out, "tunables=glibc.malloc.check=0:glibc.malloc.hugetlb=1\narg=info\n");
  r = RunCommand(Launch("env -u VDTM_NO_HUGEPAGES GLIBC_TUNABLES=glibc.malloc.hugetlb=0", "info"));
  EXPECT_EQ(r.out, "tunables=glibc.malloc.hugetlb=0\narg=info\n");  // the user's choice stands
  r = RunCommand(Launch("env -u GLIBC_TUNABLES VDTM_NO_HUGEPAGES=1", "info"));
  EXPECT_EQ(r.out, "tunables=unset\narg=info\n");
}

TEST_F(Launcher, NamesTheMissingProgram) {
  std::filesystem::remove(dir_.path() / "vdtm-core");
  const test_util::CommandResult r = RunCommand(Launch("", "--version"));
  EXPECT_EQ(r.exit_code, 127);
  EXPECT_EQ(r.out, "");
  EXPECT_EQ(r.err, "vdtm: error: cannot run " + (dir_.path() / "vdtm-core").string() +
                       ": No such file or directory\n");
}

TEST(LauncherAndCore, TheBuiltCommandRunsTheProgram) {
  const test_util::CommandResult r = RunCommand(test_util::Vdtm() + " --version");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_EQ(r.out, "vdtm 0.1.0\n");
}

}  // namespace
}  // namespace vdtm
