// The glibc tunable that backs malloc with transparent huge pages (allocator.h), as one header
// with no dependencies: the launcher (src/launcher) sets it too, and links nothing of vdtm.
#pragma once

#include <cstring>
#include <string>

namespace vdtm {

// The value GLIBC_TUNABLES should take for huge pages, from its current value (null when unset)
// and VDTM_NO_HUGEPAGES's (null when unset): true and `*tunables` set when it must change; false
// when the tunable is already there or VDTM_NO_HUGEPAGES=1 opts out.
inline bool HugePageTunables(const char* current, const char* opt_out, std::string* tunables) {
  if (opt_out != nullptr && std::strcmp(opt_out, "1") == 0) return false;
  const std::string now = current != nullptr ? current : "";
  if (now.find("glibc.malloc.hugetlb") != std::string::npos) return false;
  *tunables = now.empty() ? "glibc.malloc.hugetlb=1" : now + ":glibc.malloc.hugetlb=1";
  return true;
}

}  // namespace vdtm
