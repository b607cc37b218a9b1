#include "firmware/node/fc_node_frames.hpp"

namespace cfn::node {
namespace {

template <typename Msg>
proto::Subscription subscription_of() {
  return proto::Subscription{Msg::kSubjectId, static_cast<std::uint16_t>(Msg::kPayloadSize),
                             kTransferTimeoutUs};
}

template <typename Msg>
bool decode_into(const proto::Transfer& t, Msg& msg) {
  return proto::decode(t.payload, t.payload_size, msg);
}

}  // namespace

FcNodeFrames::FcNodeFrames(const fc::Config& config, std::uint8_t node_id, const Networks& networks)
    : node_(config, networks), node_id_(node_id) {
  rx_.subscribe(subscription_of<proto::ClockTick>());
  rx_.subscribe(subscription_of<proto::Imu>());
  rx_.subscribe(subscription_of<proto::StateEstimate>());
  rx_.subscribe(subscription_of<proto::GroundTruthWaypoints>());
  rx_.subscribe(subscription_of<proto::CameraFrame>());
  rx_.subscribe(subscription_of<proto::ModeCommand>());
}

const Outbox& FcNodeFrames::on_frame(const proto::Frame& frame) {
  out_.count = 0;
  ++counters_.frames;
  proto::Transfer t;
  const proto::RxResult r = rx_.accept(frame, now_us_, t);
  if (r == proto::RxResult::TransferComplete) {
    ++counters_.transfers;
    dispatch(t);
  } else if (r != proto::RxResult::Accepted) {
    ++counters_.rx_errors;
    if (r == proto::RxResult::NotSubscribed) ++counters_.not_subscribed;
  }
  return out_;
}

void FcNodeFrames::dispatch(const proto::Transfer& t) {
  // A bad control input also latches the invalid-input flag; a bad camera frame only counts.
  bool ok = false;
  bool control = true;
  switch (t.id.subject_id) {
    case proto::ClockTick::kSubjectId: {
      proto::ClockTick m;
      ok = decode_into(t, m);
      if (ok) on_tick(m);
      break;
    }
    case proto::Imu::kSubjectId: {
      proto::Imu m;
      ok = decode_into(t, m);
      if (ok) node_.on_message(m);
      break;
    }
    case proto::StateEstimate::kSubjectId: {
      proto::StateEstimate m;
      ok = decode_into(t, m);
      if (ok) node_.on_message(m);
      break;
    }
    case proto::GroundTruthWaypoints::kSubjectId: {
      proto::GroundTruthWaypoints m;
      ok = decode_into(t, m);
      if (ok) node_.on_message(m);
      break;
    }
    case proto::CameraFrame::kSubjectId: {
      control = false;
      // 3 kB: decoded straight into the node's own buffer would need access; the stack copy is
      // bounded and the same on every step.
      proto::CameraFrame m;
      ok = decode_into(t, m);
      if (ok) node_.on_message(m);
      break;
    }
    case proto::ModeCommand::kSubjectId: {
      proto::ModeCommand m;
      ok = decode_into(t, m);
      if (ok) node_.on_message(m);
      break;
    }
    default: control = false; break;
  }
  if (!ok) {
    ++counters_.decode_errors;
    if (control) invalid_input_ = true;
  }
}

template <typename Msg>
void FcNodeFrames::publish(const Msg& msg, std::uint8_t transfer_id) {
  std::array<std::uint8_t, Msg::kPayloadSize> payload{};
  const std::size_t size = proto::encode(msg, payload.data(), payload.size());
  proto::TransferSegmenter seg =
      proto::make_segmenter<Msg>(transfer_id, payload.data(), size, proto::kCanFdMaxLength, node_id_);
  proto::Frame f;
  while (out_.count < Outbox::kCapacity && seg.next(f)) out_.frames[out_.count++] = f;
}

void FcNodeFrames::on_tick(const proto::ClockTick& tick) {
  const Answer* a = node_.on_clock(tick);
  if (a == nullptr) return;  // stale or incomplete: no answer; the host asks again
  if (!a->repeat) {
    now_us_ = tick.time_us;  // the reassembler's clock: only ever the time of a step flown
    const std::uint64_t second = tick.time_us / kStatusPeriodUs;
    parts_ = a->telemetry_due ? proto::kAnswerHasTelemetry : 0U;
    if (!status_sent_ || second != last_status_second_) {
      status_sent_ = true;
      last_status_second_ = second;
      parts_ = static_cast<std::uint8_t>(parts_ | proto::kAnswerHasStatus);
    }
  }
  // A repeat sends the same parts again, each as a new transfer (new transfer-ID), so a host
  // that lost any of them receives the whole answer; one that had them ignores the copies.
  if ((parts_ & proto::kAnswerHasTelemetry) != 0U) publish(a->telemetry, tid_telemetry_.next());
  if ((parts_ & proto::kAnswerHasStatus) != 0U) publish(status(), tid_status_.next());
  proto::MotorCommand motors = a->motors;
  motors.parts = parts_;
  publish(motors, tid_motors_.next());
}

proto::FirmwareStatus FcNodeFrames::status() const {
  proto::FirmwareStatus s = node_.status();
  s.rx_errors = counters_.rx_errors;
  s.decode_errors = counters_.decode_errors;
  s.bus_dropped = bus_dropped_;
  if (invalid_input_) s.failsafe_flags = static_cast<std::uint16_t>(s.failsafe_flags | proto::kFailsafeInvalidInput);
  return s;
}

const Outbox& FcNodeFrames::announce() {
  out_.count = 0;
  publish(status(), kAnnounceTransferId);
  return out_;
}

}  // namespace cfn::node
