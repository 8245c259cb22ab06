// vdtm: the command users run. It starts the program proper, vdtm-core beside it, with huge
// pages for malloc (core/allocator.h: UseHugePagesForLargeBuffers). glibc reads that setting only
// when a process starts, and vdtm-core loads ~280 shared libraries (OpenImageIO's) before main,
// ~0.3 s on this project's VM: setting it here, in a program that loads only the C library,
// spares vdtm-core the re-execution of itself that would load them twice.
#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include <unistd.h>

#include "core/hugepage_tunable.h"

int main(int /*argc*/, char** argv) {
  char self[PATH_MAX];
  const ssize_t length = ::readlink("/proc/self/exe", self, sizeof(self) - 1);
  if (length <= 0) {
    std::fprintf(stderr, "vdtm: error: cannot find this program's folder (/proc/self/exe: %s)\n",
                 std::strerror(errno));
    return 127;
  }
  self[length] = '\0';
  std::string program(self);
  program.erase(program.rfind('/') + 1);
  program += "vdtm-core";

  std::string tunables;
  if (vdtm::HugePageTunables(std::getenv("GLIBC_TUNABLES"), std::getenv("VDTM_NO_HUGEPAGES"),
                             &tunables)) {
    ::setenv("GLIBC_TUNABLES", tunables.c_str(), 1);  // on failure vdtm-core sets it itself
  }
  ::execv(program.c_str(), argv);  // argv unchanged: messages name the command as typed
  std::fprintf(stderr, "vdtm: error: cannot run %s: %s\n", program.c_str(), std::strerror(errno));
  return 127;
}
