// gtest_lite: the small GoogleTest-compatible runner used for target (Cortex-M7 under QEMU) tests.
//
// The same test sources build on the host against real GoogleTest and on the target against
// this header, so test sources keep to exactly this subset:
//   TEST(Suite, Name), TEST_F(Fixture, Name) with a fixture derived from ::testing::Test that
//   overrides SetUp() / TearDown();
//   EXPECT_ / ASSERT_ TRUE FALSE EQ NE LT LE GT GE NEAR;
//   `<< value` after any of them, for integers, bool, double and const char* (cast enum
//   classes to an integer yourself, as on the host).
// Tests register themselves from static constructors (the target's reset handler runs
// .init_array) and run in registration order. Every test prints one line, `[ OK ] Suite.Name`
// or `[ FAILED ] Suite.Name` after its failure reports (`file:line: Failure` and the values),
// and the run ends with the line `N passed, N failed`. main() (gtest_lite_main.cpp) returns 1
// when any test failed or when no test registered at all (static constructors not run).
//
// No heap, no iostream, no exceptions: text is built in fixed buffers (longer text is cut, and
// marked with "...") and handed line by line to cfn_gtest_lite_write(), which the platform
// provides (firmware/platform/cortex_m: semihosting).
#ifndef CFN_TESTS_SUPPORT_GTEST_LITE_GTEST_H
#define CFN_TESTS_SUPPORT_GTEST_LITE_GTEST_H

#include <cstddef>
#include <cstdint>
#include <type_traits>

extern "C" void cfn_gtest_lite_write(const char* text);

namespace testing {

// Base of every test; fixtures derive from it and override SetUp/TearDown.
class Test {
 public:
  virtual ~Test() = default;
  virtual void SetUp() {}
  virtual void TearDown() {}
  virtual void TestBody() = 0;
};

namespace internal {

// Text of one report; a fixed buffer that silently cuts overlong text and marks the cut.
class Message {
 public:
  static constexpr std::size_t kCapacity = 384;

  Message() { text_[0] = '\0'; }

  const char* c_str() const { return text_; }
  bool empty() const { return length_ == 0; }

  Message& operator<<(const Message& other) { return Append(other.c_str()); }

  template <typename T>
  Message& operator<<(const T& value) {
    AppendValue(value);
    return *this;
  }

  Message& Append(const char* text) {
    if (text == nullptr) {
      return Append("(null)");
    }
    for (std::size_t i = 0; text[i] != '\0'; ++i) {
      AppendChar(text[i]);
    }
    return *this;
  }

  void AppendChar(char c) {
    if (length_ + 1 < kCapacity) {
      text_[length_++] = c;
      text_[length_] = '\0';
    } else if (!truncated_) {
      truncated_ = true;
      for (std::size_t i = kCapacity - 4; i < kCapacity - 1; ++i) {
        text_[i] = '.';
      }
    }
  }

  void AppendUnsigned(std::uint64_t value) {
    char digits[20];
    std::size_t n = 0;
    do {
      digits[n++] = static_cast<char>('0' + value % 10u);
      value /= 10u;
    } while (value != 0u);
    while (n > 0) {
      AppendChar(digits[--n]);
    }
  }

  void AppendSigned(std::int64_t value) {
    if (value < 0) {
      AppendChar('-');
      // Negate in unsigned arithmetic so that INT64_MIN prints correctly.
      AppendUnsigned(~static_cast<std::uint64_t>(value) + 1u);
    } else {
      AppendUnsigned(static_cast<std::uint64_t>(value));
    }
  }

  void AppendHex(std::uintptr_t value) {
    Append("0x");
    char digits[2 * sizeof(std::uintptr_t)];
    std::size_t n = 0;
    do {
      digits[n++] = "0123456789abcdef"[value & 0xFu];
      value >>= 4u;
    } while (value != 0u);
    while (n > 0) {
      AppendChar(digits[--n]);
    }
  }

  // Doubles without printf: fixed notation with up to 9 decimals (trailing zeros dropped) for
  // moderate magnitudes, otherwise d.ddddde[+-]xx with 6 significant digits.
  void AppendDouble(double value) {
    if (value != value) {
      Append("nan");
      return;
    }
    if (value < 0.0) {
      AppendChar('-');
      value = -value;
    }
    if (value > 1.7976931348623157e308) {
      Append("inf");
      return;
    }
    if (value == 0.0 || (value >= 1e-4 && value < 1e15)) {
      constexpr std::uint64_t kScale = 1000000000u;  // 9 decimals
      std::uint64_t whole = static_cast<std::uint64_t>(value);
      std::uint64_t fraction =
          static_cast<std::uint64_t>((value - static_cast<double>(whole)) * 1e9 + 0.5);
      if (fraction >= kScale) {
        ++whole;
        fraction -= kScale;
      }
      AppendUnsigned(whole);
      if (fraction != 0u) {
        char decimals[9];
        for (int i = 8; i >= 0; --i) {
          decimals[i] = static_cast<char>('0' + fraction % 10u);
          fraction /= 10u;
        }
        int last = 8;
        while (decimals[last] == '0') {
          --last;
        }
        AppendChar('.');
        for (int i = 0; i <= last; ++i) {
          AppendChar(decimals[i]);
        }
      }
      return;
    }
    int exponent = 0;
    while (value >= 10.0 && exponent < 400) {  // bounded: doubles stop at 1.8e308
      value /= 10.0;
      ++exponent;
    }
    while (value < 1.0 && exponent > -400) {
      value *= 10.0;
      --exponent;
    }
    std::uint64_t mantissa = static_cast<std::uint64_t>(value * 1e5 + 0.5);  // 6 digits
    if (mantissa >= 1000000u) {
      mantissa /= 10u;
      ++exponent;
    }
    AppendUnsigned(mantissa / 100000u);
    AppendChar('.');
    char decimals[5];
    for (int i = 4; i >= 0; --i) {
      decimals[i] = static_cast<char>('0' + mantissa % 10u);
      mantissa /= 10u;
    }
    for (char d : decimals) {
      AppendChar(d);
    }
    AppendChar('e');
    AppendChar(exponent < 0 ? '-' : '+');
    const int magnitude = exponent < 0 ? -exponent : exponent;
    if (magnitude < 10) {
      AppendChar('0');
    }
    AppendUnsigned(static_cast<std::uint64_t>(magnitude));
  }

  // Prints a value the way a failure report shows it.
  template <typename T>
  void AppendValue(const T& value) {
    using Plain = std::remove_cv_t<T>;
    if constexpr (std::is_same_v<Plain, bool>) {
      Append(value ? "true" : "false");
    } else if constexpr (std::is_integral_v<Plain> && std::is_signed_v<Plain>) {
      AppendSigned(static_cast<std::int64_t>(value));
    } else if constexpr (std::is_integral_v<Plain>) {
      AppendUnsigned(static_cast<std::uint64_t>(value));
    } else if constexpr (std::is_enum_v<Plain>) {
      AppendValue(static_cast<std::underlying_type_t<Plain>>(value));
    } else if constexpr (std::is_floating_point_v<Plain>) {
      AppendDouble(static_cast<double>(value));
    } else if constexpr (std::is_same_v<std::decay_t<Plain>, const char*> ||
                         std::is_same_v<std::decay_t<Plain>, char*>) {
      Append(value);
    } else if constexpr (std::is_null_pointer_v<Plain>) {
      Append("nullptr");
    } else if constexpr (std::is_pointer_v<Plain>) {
      AppendHex(reinterpret_cast<std::uintptr_t>(value));
    } else {
      // Like GoogleTest: the object's bytes in memory order (e.g. a Q16 one is 00-00-01-00).
      AppendUnsigned(sizeof(T));
      Append("-byte object <");
      const unsigned char* bytes = reinterpret_cast<const unsigned char*>(&value);
      constexpr std::size_t kShownBytes = sizeof(T) < 32 ? sizeof(T) : 32;
      for (std::size_t i = 0; i < kShownBytes; ++i) {
        if (i != 0) {
          AppendChar('-');
        }
        AppendChar("0123456789ABCDEF"[bytes[i] >> 4u]);
        AppendChar("0123456789ABCDEF"[bytes[i] & 0xFu]);
      }
      Append(sizeof(T) > kShownBytes ? " ...>" : ">");
    }
  }

 private:
  char text_[kCapacity];
  std::size_t length_ = 0;
  bool truncated_ = false;
};

// Outcome of one check: success, or the description of what failed.
class Result {
 public:
  static Result Success() { return Result(true); }
  static Result Failure() { return Result(false); }
  explicit operator bool() const { return passed_; }
  Message& message() { return message_; }
  const Message& message() const { return message_; }

 private:
  explicit Result(bool passed) : passed_(passed) {}
  bool passed_;
  Message message_;
};

// Status of the test that is running.
struct RunState {
  bool failed = false;
  bool fatal = false;  // an ASSERT_ failed: the rest of SetUp/TestBody was skipped
};
inline RunState& CurrentRun() {
  static RunState state;  // constant-initialised: no guard, no constructor in .init_array
  return state;
}

// Reports a failed check at file:line once the user's `<<` message is complete.
class AssertHelper {
 public:
  AssertHelper(const char* file, int line, const Result& result, bool fatal)
      : file_(file), line_(line), result_(result), fatal_(fatal) {}

  void operator=(const Message& user_message) const {
    Message line;
    line << file_ << ":" << line_ << ": Failure\n";
    cfn_gtest_lite_write(line.c_str());
    Message detail;
    detail << result_.message() << "\n";
    cfn_gtest_lite_write(detail.c_str());
    if (!user_message.empty()) {
      Message note;
      note << user_message << "\n";
      cfn_gtest_lite_write(note.c_str());
    }
    CurrentRun().failed = true;
    if (fatal_) {
      CurrentRun().fatal = true;
    }
  }

 private:
  const char* file_;
  int line_;
  const Result& result_;
  bool fatal_;
};

inline Result CheckBool(bool actual, const char* expression, bool expected) {
  if (actual == expected) {
    return Result::Success();
  }
  Result result = Result::Failure();
  result.message() << "Value of: " << expression << "\n  Actual: " << actual
                   << "\nExpected: " << expected;
  return result;
}

// One comparison operator of EXPECT_EQ and friends.
struct Equal {
  static constexpr const char* kSymbol = "==";
  template <typename A, typename B>
  static bool Holds(const A& a, const B& b) { return a == b; }
};
struct NotEqual {
  static constexpr const char* kSymbol = "!=";
  template <typename A, typename B>
  static bool Holds(const A& a, const B& b) { return a != b; }
};
struct Less {
  static constexpr const char* kSymbol = "<";
  template <typename A, typename B>
  static bool Holds(const A& a, const B& b) { return a < b; }
};
struct LessEqual {
  static constexpr const char* kSymbol = "<=";
  template <typename A, typename B>
  static bool Holds(const A& a, const B& b) { return a <= b; }
};
struct Greater {
  static constexpr const char* kSymbol = ">";
  template <typename A, typename B>
  static bool Holds(const A& a, const B& b) { return a > b; }
};
struct GreaterEqual {
  static constexpr const char* kSymbol = ">=";
  template <typename A, typename B>
  static bool Holds(const A& a, const B& b) { return a >= b; }
};

template <typename Operator, typename A, typename B>
Result Compare(const char* a_expression, const char* b_expression, const A& a, const B& b) {
  if (Operator::Holds(a, b)) {
    return Result::Success();
  }
  Result result = Result::Failure();
  result.message() << "Expected: (" << a_expression << ") " << Operator::kSymbol << " ("
                   << b_expression << "), actual: ";
  result.message().AppendValue(a);
  result.message() << " vs ";
  result.message().AppendValue(b);
  return result;
}

inline Result CompareNear(const char* a_expression, const char* b_expression,
                          const char* tolerance_expression, double a, double b,
                          double tolerance) {
  const double difference = a > b ? a - b : b - a;
  if (difference <= tolerance) {  // a NaN anywhere fails, as in GoogleTest
    return Result::Success();
  }
  Result result = Result::Failure();
  result.message() << "The difference between " << a_expression << " and " << b_expression
                   << " is " << difference << ", which exceeds " << tolerance_expression
                   << ", where\n" << a_expression << " evaluates to " << a << ",\n"
                   << b_expression << " evaluates to " << b << ", and\n"
                   << tolerance_expression << " evaluates to " << tolerance << ".";
  return result;
}

// One registered test; an intrusive list, so registration needs no heap and no capacity.
struct TestInfo {
  const char* suite;
  const char* name;
  void (*run)();
  TestInfo* next;
};

struct Registry {
  TestInfo* first = nullptr;
  TestInfo* last = nullptr;
  std::size_t count = 0;
};
inline Registry& TestRegistry() {
  static Registry registry;  // constant-initialised
  return registry;
}

struct Registrar {
  explicit Registrar(TestInfo& info) {
    Registry& registry = TestRegistry();
    info.next = nullptr;
    if (registry.last == nullptr) {
      registry.first = &info;
    } else {
      registry.last->next = &info;
    }
    registry.last = &info;
    ++registry.count;
  }
};

// Runs one test object as GoogleTest does: TearDown runs even when SetUp failed fatally.
inline void RunTestBody(Test& test) {
  test.SetUp();
  if (!CurrentRun().fatal) {
    test.TestBody();
  }
  test.TearDown();
}

// Runs every registered test; returns 0 when all passed and at least one ran.
inline int RunAllTests() {
  std::size_t passed = 0;
  std::size_t failed = 0;
  for (TestInfo* info = TestRegistry().first; info != nullptr; info = info->next) {
    CurrentRun() = RunState{};
    info->run();
    Message line;
    line << (CurrentRun().failed ? "[ FAILED ] " : "[ OK ] ") << info->suite << "." << info->name
         << "\n";
    cfn_gtest_lite_write(line.c_str());
    if (CurrentRun().failed) {
      ++failed;
    } else {
      ++passed;
    }
  }
  if (passed + failed == 0) {
    cfn_gtest_lite_write("gtest_lite: no tests registered (were static constructors run?)\n");
  }
  Message summary;
  summary << passed << " passed, " << failed << " failed\n";
  cfn_gtest_lite_write(summary.c_str());
  return (failed != 0 || passed == 0) ? 1 : 0;
}

}  // namespace internal
}  // namespace testing

// `switch (0) case 0: default:` keeps a user's `if (...) EXPECT_...; else ...` unambiguous.
#define CFN_GTL_CHECK_(result_expression, on_failure)                                   \
  switch (0)                                                                            \
  case 0:                                                                               \
  default:                                                                              \
    if (const ::testing::internal::Result cfn_gtl_result = (result_expression)) {       \
    } else                                                                              \
      on_failure ::testing::internal::AssertHelper(__FILE__, __LINE__, cfn_gtl_result,  \
                                                   CFN_GTL_IS_FATAL_##on_failure) =     \
          ::testing::internal::Message()

#define CFN_GTL_IS_FATAL_return true
#define CFN_GTL_IS_FATAL_ false
#define CFN_GTL_EXPECT_(result_expression) CFN_GTL_CHECK_(result_expression, )
#define CFN_GTL_ASSERT_(result_expression) CFN_GTL_CHECK_(result_expression, return)

#define CFN_GTL_CMP_(op, a, b) ::testing::internal::Compare<::testing::internal::op>(#a, #b, a, b)

#define EXPECT_TRUE(condition) \
  CFN_GTL_EXPECT_(::testing::internal::CheckBool(static_cast<bool>(condition), #condition, true))
#define EXPECT_FALSE(condition) \
  CFN_GTL_EXPECT_(::testing::internal::CheckBool(static_cast<bool>(condition), #condition, false))
#define ASSERT_TRUE(condition) \
  CFN_GTL_ASSERT_(::testing::internal::CheckBool(static_cast<bool>(condition), #condition, true))
#define ASSERT_FALSE(condition) \
  CFN_GTL_ASSERT_(::testing::internal::CheckBool(static_cast<bool>(condition), #condition, false))

#define EXPECT_EQ(a, b) CFN_GTL_EXPECT_(CFN_GTL_CMP_(Equal, a, b))
#define EXPECT_NE(a, b) CFN_GTL_EXPECT_(CFN_GTL_CMP_(NotEqual, a, b))
#define EXPECT_LT(a, b) CFN_GTL_EXPECT_(CFN_GTL_CMP_(Less, a, b))
#define EXPECT_LE(a, b) CFN_GTL_EXPECT_(CFN_GTL_CMP_(LessEqual, a, b))
#define EXPECT_GT(a, b) CFN_GTL_EXPECT_(CFN_GTL_CMP_(Greater, a, b))
#define EXPECT_GE(a, b) CFN_GTL_EXPECT_(CFN_GTL_CMP_(GreaterEqual, a, b))
#define ASSERT_EQ(a, b) CFN_GTL_ASSERT_(CFN_GTL_CMP_(Equal, a, b))
#define ASSERT_NE(a, b) CFN_GTL_ASSERT_(CFN_GTL_CMP_(NotEqual, a, b))
#define ASSERT_LT(a, b) CFN_GTL_ASSERT_(CFN_GTL_CMP_(Less, a, b))
#define ASSERT_LE(a, b) CFN_GTL_ASSERT_(CFN_GTL_CMP_(LessEqual, a, b))
#define ASSERT_GT(a, b) CFN_GTL_ASSERT_(CFN_GTL_CMP_(Greater, a, b))
#define ASSERT_GE(a, b) CFN_GTL_ASSERT_(CFN_GTL_CMP_(GreaterEqual, a, b))

#define EXPECT_NEAR(a, b, tolerance) \
  CFN_GTL_EXPECT_(::testing::internal::CompareNear(#a, #b, #tolerance, a, b, tolerance))
#define ASSERT_NEAR(a, b, tolerance) \
  CFN_GTL_ASSERT_(::testing::internal::CompareNear(#a, #b, #tolerance, a, b, tolerance))

#define CFN_GTL_TEST_(suite, name, parent)                                                   \
  class suite##_##name##_Test : public parent {                                              \
   public:                                                                                   \
    void TestBody() override;                                                                \
    static void Run() {                                                                      \
      suite##_##name##_Test test;                                                            \
      ::testing::internal::RunTestBody(test);                                                \
    }                                                                                        \
  };                                                                                         \
  static ::testing::internal::TestInfo suite##_##name##_test_info{                           \
      #suite, #name, &suite##_##name##_Test::Run, nullptr};                                  \
  static const ::testing::internal::Registrar suite##_##name##_registrar{                    \
      suite##_##name##_test_info};                                                           \
  void suite##_##name##_Test::TestBody()

#define TEST(suite, name) CFN_GTL_TEST_(suite, name, ::testing::Test)
#define TEST_F(fixture, name) CFN_GTL_TEST_(fixture, name, fixture)

#endif  // CFN_TESTS_SUPPORT_GTEST_LITE_GTEST_H
