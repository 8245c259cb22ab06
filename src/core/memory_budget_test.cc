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

}  // namespace
}  // namespace vdtm
