#include "transport/can_tools.hpp"

#include <cstdio>
#include <cstring>
#include <sstream>
#include <vector>

namespace cfn::transport {

struct TransferDecoder::Impl {
  proto::Reassembler<proto::kCatalogSize, 32, proto::kMaxPayloadSize> rx;
};

TransferDecoder::TransferDecoder() : impl_(std::make_unique<Impl>()) {
  for (const proto::CatalogEntry& e : proto::catalog()) {
    impl_->rx.subscribe(proto::Subscription{e.subject_id, e.payload_size, kTransferIdTimeoutUs});
  }
}

TransferDecoder::~TransferDecoder() = default;

const proto::RxCounters& TransferDecoder::counters() const { return impl_->rx.counters(); }

std::optional<TransferDecoder::Decoded> TransferDecoder::feed(const CanFrame& frame, std::uint64_t timestamp_us) {
  proto::Frame f;
  f.can_id = frame.extended ? frame.id : 0xFFFFFFFFU;  // a standard ID is malformed for Cyphal
  f.size = frame.len;
  f.data = frame.data;
  Decoded d;
  if (impl_->rx.accept(f, timestamp_us, d.transfer) != proto::RxResult::TransferComplete) return std::nullopt;
  d.timestamp_us = d.transfer.timestamp_us;
  d.entry = proto::find_message(d.transfer.id.subject_id);
  return d;
}

namespace {

// Prints fields as name=value; consecutive fields with one name form a list [a, b, c].
class TextSink final : public proto::FieldSink {
 public:
  void integer(const char* name, std::int64_t value) override { add(name, std::to_string(value)); }
  void q16(const char* name, std::int32_t raw) override {
    char text[32];
    std::snprintf(text, sizeof text, "%.5f", static_cast<double>(raw) / 65536.0);
    add(name, text);
  }
  void bytes(const char* name, const std::uint8_t* data, std::size_t size) override {
    std::string text = "<" + std::to_string(size) + " bytes:";
    char hex[4];
    for (std::size_t i = 0; i < size && i < 8; ++i) {
      std::snprintf(hex, sizeof hex, " %02X", data[i]);
      text += hex;
    }
    text += size > 8 ? " ...>" : ">";
    add(name, text);
  }
  std::string finish() {
    close_list();
    return out_.str();
  }

 private:
  void add(const char* name, const std::string& value) {
    if (last_ != nullptr && std::strcmp(name, last_) == 0) {
      list_.push_back(value);
      return;
    }
    close_list();
    last_ = name;
    list_.push_back(value);
  }
  void close_list() {
    if (last_ == nullptr) return;
    out_ << ' ' << last_ << '=';
    if (list_.size() == 1) {
      out_ << list_[0];
    } else {
      out_ << '[';
      for (std::size_t i = 0; i < list_.size(); ++i) out_ << (i ? ", " : "") << list_[i];
      out_ << ']';
    }
    list_.clear();
    last_ = nullptr;
  }
  std::ostringstream out_;
  const char* last_ = nullptr;
  std::vector<std::string> list_;
};

std::string seconds(std::uint64_t us) {
  char text[32];
  std::snprintf(text, sizeof text, "%llu.%06llu", static_cast<unsigned long long>(us / 1'000'000U),
                static_cast<unsigned long long>(us % 1'000'000U));
  return text;
}

}  // namespace

std::string describe_transfer(const TransferDecoder::Decoded& d) {
  std::ostringstream line;
  line << seconds(d.timestamp_us) << ' ' << (d.entry ? d.entry->name : "unknown")
       << " subject=" << d.transfer.id.subject_id << " src=" << int{d.transfer.id.source_node_id}
       << " tid=" << int{d.transfer.transfer_id};
  TextSink sink;
  if (d.entry == nullptr || !d.entry->print(d.transfer.payload, d.transfer.payload_size, sink)) {
    line << " undecodable (" << d.transfer.payload_size << " bytes)";
    return line.str();
  }
  line << sink.finish();
  return line.str();
}

DecodeSummary decode_log(std::istream& in, const std::string& source_name, std::ostream& out) {
  CandumpReader reader(in, source_name);
  TransferDecoder decoder;
  DecodeSummary summary;
  while (auto record = reader.next()) {
    ++summary.frames;
    if (auto d = decoder.feed(record->frame, record->timestamp_us)) {
      ++summary.transfers;
      TextSink probe;
      if (d->entry == nullptr || !d->entry->print(d->transfer.payload, d->transfer.payload_size, probe)) {
        ++summary.undecodable;
      }
      out << describe_transfer(*d) << '\n';
    }
  }
  summary.rx = decoder.counters();
  const proto::RxCounters& c = summary.rx;
  out << "# frames=" << summary.frames << " transfers=" << summary.transfers
      << " undecodable=" << summary.undecodable << " not_subscribed=" << c.not_subscribed
      << " malformed=" << c.malformed << " missing_start=" << c.missing_start
      << " wrong_toggle=" << c.wrong_toggle << " duplicate=" << c.duplicate
      << " crc_error=" << c.crc_error << " timed_out=" << c.timed_out
      << " out_of_sessions=" << c.out_of_sessions << '\n';
  return summary;
}

RecordSummary record(Bus& bus, std::ostream& out, std::uint64_t max_frames,
                     std::chrono::microseconds idle_timeout, const std::string& interface_name) {
  CandumpWriter writer(out, interface_name);
  proto::Reassembler<1, 4, proto::ClockTick::kPayloadSize> clock;
  clock.subscribe(proto::Subscription{proto::ClockTick::kSubjectId,
                                      static_cast<std::uint16_t>(proto::ClockTick::kPayloadSize),
                                      TransferDecoder::kTransferIdTimeoutUs});
  RecordSummary summary;
  while (max_frames == 0 || summary.frames < max_frames) {
    const std::optional<CanFrame> frame = bus.receive(idle_timeout);
    if (!frame) break;
    if (frame->extended && proto::is_valid_frame_length(frame->len)) {
      proto::Frame f = to_protocol(*frame);
      proto::Transfer t;
      proto::ClockTick tick;
      // The clock's own reassembly runs on the previous simulated time; only its result moves it.
      if (clock.accept(f, summary.last_time_us, t) == proto::RxResult::TransferComplete &&
          proto::decode(t.payload, t.payload_size, tick) && tick.time_us >= summary.last_time_us) {
        summary.last_time_us = tick.time_us;
      }
    }
    writer.write(summary.last_time_us, *frame);
    ++summary.frames;
  }
  out.flush();
  return summary;
}

void print_bus_load(std::ostream& out, const proto::BusTiming& timing) {
  const proto::BusLoad load = proto::bus_load(timing);
  char line[160];
  std::snprintf(line, sizeof line, "CAN FD, nominal %u bit/s, data %u bit/s, 29-bit IDs, BRS, worst-case stuffing\n",
                timing.nominal_bps, timing.data_bps);
  out << line;
  std::snprintf(line, sizeof line, "%-22s %7s %6s %6s %10s %12s %8s\n", "message", "subject", "rate",
                "frames", "wire bytes", "us/transfer", "load %");
  out << line;
  for (const proto::MessageLoad& m : load.messages) {
    std::snprintf(line, sizeof line, "%-22s %7u %6u %6u %10u %12.3f %8.3f\n", m.name, unsigned{m.subject_id},
                  unsigned{m.rate_hz}, m.frames_per_transfer, m.wire_bytes_per_transfer,
                  static_cast<double>(m.transfer_time_ps) / 1e6, static_cast<double>(m.load_ppm) / 1e4);
    out << line;
  }
  std::snprintf(line, sizeof line, "%-22s %7s %6s %6s %10s %12s %8.3f  (budget %.0f %%: %s)\n", "total", "", "", "",
                "", "", static_cast<double>(load.total_ppm) / 1e4,
                static_cast<double>(proto::kBusLoadBudgetPpm) / 1e4,
                load.total_ppm <= proto::kBusLoadBudgetPpm ? "ok" : "OVER");
  out << line;
}

}  // namespace cfn::transport
