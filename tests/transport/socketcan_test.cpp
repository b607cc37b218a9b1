// SocketCAN needs a kernel with CAN (and a vcan0, see docs/protocol.md). Where the kernel has
// none, socket(PF_CAN) fails with EAFNOSUPPORT and these tests skip, printing that reason.
#include "transport/bus.hpp"
#include "transport/socketcan.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <memory>

namespace cfn::transport {
namespace {

using namespace std::chrono_literals;

std::unique_ptr<Bus> open_or_skip_reason(const std::string& spec, std::string& reason) {
  try {
    return open_bus(spec);
  } catch (const SocketCanUnavailable& e) {
    reason = e.what();
  } catch (const TransportError& e) {
    reason = e.what();  // e.g. the kernel has CAN but no vcan0 was set up
  }
  return nullptr;
}

TEST(SocketCan, TwoSocketsOnVcan0ExchangeAnFdFrame) {
  std::string reason;
  auto a = open_or_skip_reason("socketcan:vcan0", reason);
  auto b = a ? open_or_skip_reason("socketcan:vcan0", reason) : nullptr;
  if (!a || !b) GTEST_SKIP() << reason;
  CanFrame f;
  f.id = 0x08606401U;
  f.len = 16;
  f.data[0] = 0x5A;
  a->send(f);
  const auto got = b->receive(1'000'000us);
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(*got, f);
}

TEST(SocketCan, MissingKernelSupportIsReportedWithTheReason) {
  try {
    auto bus = open_bus("socketcan:vcan0");
    GTEST_SKIP() << "this kernel has SocketCAN and vcan0; nothing to report";
  } catch (const SocketCanUnavailable& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("socketcan:vcan0"), std::string::npos) << what;
    EXPECT_NE(what.find("Address family not supported"), std::string::npos) << what;
    GTEST_SKIP() << what;  // the SocketCAN transport itself cannot be exercised here
  } catch (const TransportError& e) {
    GTEST_SKIP() << e.what();  // CAN exists but vcan0 does not
  }
}

TEST(SocketCan, RejectsAnOverlongInterfaceName) {
  EXPECT_THROW(open_bus("socketcan:an-interface-name-longer-than-ifnamsiz"), TransportError);
  EXPECT_THROW(open_bus("socketcan:"), TransportError);
}

}  // namespace
}  // namespace cfn::transport
