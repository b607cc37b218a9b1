// Smoke test of the Cortex-M7 test platform: startup (.data copy, static constructors), the
// gtest_lite runner (TEST, TEST_F order, every passing check) and the semihosting exit code.
// CTest: semihosting_smoke_test passes only if this image exits 0 under QEMU.
#include <gtest/gtest.h>

#include <cstdint>

namespace {

// Lives in .data: its value must have been copied from the image by the reset handler.
volatile std::int32_t g_initialised_data = 0x5EED;
// Lives in .bss.
volatile std::int32_t g_zeroed_bss[16];

// Set by a static constructor, which only runs if the reset handler walks .init_array.
struct ConstructorProbe {
  ConstructorProbe() : value(7) {}
  std::int32_t value;
};
ConstructorProbe g_constructor_probe;

int g_set_up_calls = 0;
int g_tear_down_calls = 0;

}  // namespace

TEST(Startup, CopiesInitialisedDataToRam) { EXPECT_EQ(g_initialised_data, 0x5EED); }

TEST(Startup, ZeroesBss) {
  for (const volatile std::int32_t& word : g_zeroed_bss) {
    ASSERT_EQ(word, 0);
  }
}

TEST(Startup, RunsStaticConstructors) { EXPECT_EQ(g_constructor_probe.value, 7); }

TEST(Checks, AllComparisonsPassOnTrueRelations) {
  const std::int64_t big = std::int64_t{1} << 40;
  EXPECT_TRUE(big > 0) << "streamed " << 1 << " " << 2.5 << " text";
  EXPECT_FALSE(big < 0);
  EXPECT_EQ(big, std::int64_t{1099511627776});
  EXPECT_NE(-1, 1);
  EXPECT_LT(-3, -2);
  EXPECT_LE(4u, 4u);
  EXPECT_GT(1.5, 1.25);
  EXPECT_GE(0, 0);
  EXPECT_NEAR(0.1 + 0.2, 0.3, 1e-12);
  ASSERT_TRUE(true);
  ASSERT_EQ(2 + 2, 4);
  ASSERT_NEAR(1.0 / 3.0, 0.333333, 1e-6);
}

TEST(Checks, EnumClassComparesAfterCast) {
  enum class Mode : std::uint8_t { Off, On };
  const Mode mode = Mode::On;
  EXPECT_EQ(static_cast<int>(mode), 1) << "mode " << static_cast<int>(mode);
}

class FixtureOrder : public ::testing::Test {
 protected:
  void SetUp() override {
    ++g_set_up_calls;
    prepared_ = 42;
  }
  void TearDown() override { ++g_tear_down_calls; }
  int prepared_ = 0;
};

TEST_F(FixtureOrder, SetUpRunsBeforeTheBody) {
  EXPECT_EQ(prepared_, 42);
  EXPECT_EQ(g_set_up_calls, 1);
  EXPECT_EQ(g_tear_down_calls, 0);
}

TEST_F(FixtureOrder, TearDownRanAfterThePreviousTest) {
  EXPECT_EQ(g_set_up_calls, 2);
  EXPECT_EQ(g_tear_down_calls, 1);
}
