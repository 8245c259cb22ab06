#include "core/memory_budget.h"

#include <string>

#include <gtest/gtest.h>

#include "core/error.h"

namespace vdtm {
namespace {

TEST(MemoryBudget, WhatFitsIsAllowedAndWhatCannotExistIsRefused) {
  ASSERT_GT(PhysicalMemoryBytes(), 0u);
  EXPECT_NO_THROW(CheckFitsInMemory(1 << 20, "--size", "a small frame"));
  try {
    CheckFitsInMemory(PhysicalMemoryBytes() + 1, "--size", "a huge frame");
    FAIL() << "expected an error";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind("--size: a huge frame needs about ", 0), 0u) << what;
    EXPECT_NE(what.find(" GB of memory; this machine has "), std::string::npos) << what;
  }
}

TEST(MemoryBudget, ParsesSizesAndRefusesNonsense) {
  EXPECT_EQ(ParseByteSize("2G", "--memory-budget"), size_t{2} << 30);
  EXPECT_EQ(ParseByteSize("512MiB", "--memory-budget"), size_t{512} << 20);
  EXPECT_EQ(ParseByteSize("1.5gb", "--memory-budget"), size_t{3} << 29);
  EXPECT_EQ(ParseByteSize("4096", "--memory-budget"), 4096u);
  for (const char* bad : {"", "G", "-1G", "2X", "nan", "1e400", "2 G", "0"}) {
    try {
      ParseByteSize(bad, "--memory-budget");
      ADD_FAILURE() << bad;
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()), std::string("--memory-budget: expected a size such as 2G, "
                                                   "512M or 1.5GiB, got '") + bad + "'");
    }
  }
}

}  // namespace
}  // namespace vdtm
