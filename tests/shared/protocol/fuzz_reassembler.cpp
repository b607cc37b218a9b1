// libFuzzer target: arbitrary frame sequences into the reassembler and the catalog decoders
// (must never crash, read out of bounds or hit undefined behaviour), plus a property: any
// payload segmented at MTU 64 or 8 reassembles to exactly itself.
#include "shared/protocol/messages.hpp"
#include "tests/shared/protocol/fuzz_format.hpp"

#include <cstdlib>

namespace {

using namespace cfn::proto;

class NullSink final : public FieldSink {
 public:
  void integer(const char*, std::int64_t) override {}
  void q16(const char*, std::int32_t) override {}
  void bytes(const char*, const std::uint8_t*, std::size_t) override {}
};

void feed_records(const std::uint8_t* data, std::size_t size) {
  Reassembler<kCatalogSize, 4, kMaxPayloadSize> rx;
  for (const CatalogEntry& e : catalog()) rx.subscribe(Subscription{e.subject_id, e.payload_size, 20'000});
  std::uint64_t now = 0;
  std::size_t pos = 0;
  while (pos + 5 <= size) {
    Frame f;
    const std::uint8_t header = data[pos];
    f.size = dlc_to_length(header & 0x0FU);
    now += 1000U * (header >> 4U);
    f.can_id = 0;
    for (unsigned i = 0; i < 4; ++i) f.can_id |= std::uint32_t{data[pos + 1 + i]} << (8U * i);
    pos += 5;
    if (pos + f.size > size) break;
    for (std::size_t i = 0; i < f.size; ++i) f.data[i] = data[pos + i];
    pos += f.size;
    Transfer t;
    if (rx.accept(f, now, t) == RxResult::TransferComplete) {
      const CatalogEntry* e = find_message(t.id.subject_id);
      if (e == nullptr || t.payload_size > e->payload_size) std::abort();  // extent must hold
      NullSink sink;
      (void)e->print(t.payload, t.payload_size, sink);
    }
  }
}

void round_trip(const std::uint8_t* payload, std::size_t size, std::size_t mtu) {
  if (size > 4000) return;
  Reassembler<1, 1, 4096> rx;
  rx.subscribe(Subscription{42, 4096, 1000});
  TransferSegmenter seg(MessageId{Priority::Nominal, 42, 7}, static_cast<std::uint8_t>(size), payload, size, mtu);
  Frame f;
  Transfer t;
  bool complete = false;
  while (seg.next(f)) {
    if (complete) std::abort();  // nothing may follow the end of transfer
    complete = rx.accept(f, 0, t) == RxResult::TransferComplete;
  }
  if (!complete) std::abort();
  // Single frames keep their CAN FD padding (zeros); everything up to `size` must match.
  if (t.payload_size < size) std::abort();
  for (std::size_t i = 0; i < t.payload_size; ++i) {
    if (t.payload[i] != (i < size ? payload[i] : 0)) std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  feed_records(data + 1, size - 1);
  if ((data[0] & fuzz::kFlagRoundTrip) != 0U) {
    round_trip(data + 1, size - 1, kCanFdMaxLength);
    round_trip(data + 1, size - 1, kClassicMaxLength);
  }
  return 0;
}
