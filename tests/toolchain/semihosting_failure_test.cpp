// An image whose checks fail on purpose: the runner must report each failure with file:line
// and values, stop a test at a failed ASSERT, still run the other tests, print the summary and
// make QEMU exit nonzero. run_expect_failure.cmake checks all of that on the output.
#include <gtest/gtest.h>

namespace {
bool g_code_after_failed_assert_ran = false;
}

TEST(ExpectedFailure, ExpectEqReportsBothValues) {
  const int three = 1 + 2;
  EXPECT_EQ(three, 4) << "note " << 7 << " " << -1.5;
}

TEST(ExpectedFailure, AssertStopsTheTest) {
  ASSERT_TRUE(false);
  g_code_after_failed_assert_ran = true;
}

namespace {
struct Raw {
  unsigned char bytes[2];
  bool operator==(const Raw& other) const {
    return bytes[0] == other.bytes[0] && bytes[1] == other.bytes[1];
  }
};
}  // namespace

TEST(ExpectedFailure, UnprintableValuesShowTheirBytes) { EXPECT_EQ((Raw{{0x01, 0xAB}}), (Raw{{0x01, 0x02}})); }

TEST(ExpectedFailure, NearReportsTheDifference) { EXPECT_NEAR(1.0, 1.5, 0.25); }

TEST(AfterFailures, RunnerContinuesAndAssertReturnedEarly) {
  EXPECT_FALSE(g_code_after_failed_assert_ran);
}
