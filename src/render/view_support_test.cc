#include "render/view_support.h"

#include <gtest/gtest.h>

namespace vdtm {
namespace {

TEST(FrameRanges, ConsecutiveFramesCollapse) {
  EXPECT_EQ(FrameRanges({}), "");
  EXPECT_EQ(FrameRanges({3}), "3");
  EXPECT_EQ(FrameRanges({3, 4, 5, 7, 9, 10}), "3-5, 7, 9-10");
}

}  // namespace
}  // namespace vdtm
