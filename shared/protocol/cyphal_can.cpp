#include "shared/protocol/cyphal_can.hpp"

namespace cfn::proto {
namespace {

constexpr std::array<std::uint8_t, 16> kDlcLengths{0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};

constexpr std::uint32_t kPriorityShift = 26;
constexpr std::uint32_t kSubjectShift = 8;
constexpr std::uint32_t kServiceBit = 1UL << 25;
constexpr std::uint32_t kAnonymousBit = 1UL << 24;
constexpr std::uint32_t kReserved23Bit = 1UL << 23;
constexpr std::uint32_t kReserved22And21 = 3UL << 21;
constexpr std::uint32_t kReserved7Bit = 1UL << 7;

constexpr std::uint8_t kTailStart = 0x80U;
constexpr std::uint8_t kTailEnd = 0x40U;
constexpr std::uint8_t kTailToggle = 0x20U;
constexpr std::uint8_t kTailTransferIdMask = 0x1FU;

constexpr std::size_t kCrcSize = 2;

}  // namespace

std::uint8_t dlc_to_length(std::uint8_t dlc) { return dlc < kDlcLengths.size() ? kDlcLengths[dlc] : 0; }

std::uint8_t length_to_dlc(std::size_t length) {
  for (std::size_t dlc = 0; dlc < kDlcLengths.size(); ++dlc) {
    if (kDlcLengths[dlc] == length) return static_cast<std::uint8_t>(dlc);
  }
  return 0xFFU;
}

std::uint8_t round_up_frame_length(std::size_t length) {
  for (std::uint8_t valid : kDlcLengths) {
    if (valid >= length) return valid;
  }
  return 0xFFU;
}

bool is_valid_frame_length(std::size_t length) { return length_to_dlc(length) != 0xFFU; }

namespace {
// One byte of the CRC at a time: the table holds what the eight shift-and-xor steps of the
// polynomial do to each value of the register's top byte (512 bytes of constant data, as in
// libcanard). A camera frame's 3 kB took 21.4 us bit by bit on the host and take 7.7 us so
// (docs/protocol.md), and that CRC is on the SIL lockstep's path at both ends.
constexpr std::array<std::uint16_t, 256> make_crc_table() {
  std::array<std::uint16_t, 256> table{};
  for (std::size_t top = 0; top < table.size(); ++top) {
    std::uint16_t crc = static_cast<std::uint16_t>(top << 8U);
    for (int bit = 0; bit < 8; ++bit) {
      const bool msb = (crc & 0x8000U) != 0U;
      crc = static_cast<std::uint16_t>(crc << 1U);
      if (msb) crc = static_cast<std::uint16_t>(crc ^ 0x1021U);
    }
    table[top] = crc;
  }
  return table;
}
constexpr std::array<std::uint16_t, 256> kCrcTable = make_crc_table();
}  // namespace

std::uint16_t crc16_ccitt_false(const std::uint8_t* data, std::size_t size, std::uint16_t crc) {
  for (std::size_t i = 0; i < size; ++i) {
    const std::uint8_t top = static_cast<std::uint8_t>((crc >> 8U) ^ data[i]);
    crc = static_cast<std::uint16_t>(static_cast<std::uint16_t>(crc << 8U) ^ kCrcTable[top]);
  }
  return crc;
}

std::uint32_t make_message_can_id(const MessageId& id) {
  return (static_cast<std::uint32_t>(id.priority) & 0x7U) << kPriorityShift |
         (static_cast<std::uint32_t>(id.subject_id) & kMaxSubjectId) << kSubjectShift |
         kReserved22And21 | (static_cast<std::uint32_t>(id.source_node_id) & kMaxNodeId);
}

IdStatus parse_message_can_id(std::uint32_t can_id, MessageId& out) {
  if ((can_id & kServiceBit) != 0U) return IdStatus::Service;
  if ((can_id & (kReserved23Bit | kReserved7Bit)) != 0U) return IdStatus::ReservedBitSet;
  if ((can_id & kAnonymousBit) != 0U) return IdStatus::Anonymous;
  // Bits 22 and 21 are ignored on reception (the specification only requires sending 1s).
  out.priority = static_cast<Priority>((can_id >> kPriorityShift) & 0x7U);
  out.subject_id = static_cast<std::uint16_t>((can_id >> kSubjectShift) & kMaxSubjectId);
  out.source_node_id = static_cast<std::uint8_t>(can_id & kMaxNodeId);
  return IdStatus::Message;
}

std::uint8_t make_tail(const Tail& tail) {
  return static_cast<std::uint8_t>((tail.start ? kTailStart : 0U) | (tail.end ? kTailEnd : 0U) |
                                   (tail.toggle ? kTailToggle : 0U) |
                                   (tail.transfer_id & kTailTransferIdMask));
}

Tail parse_tail(std::uint8_t byte) {
  Tail t;
  t.start = (byte & kTailStart) != 0U;
  t.end = (byte & kTailEnd) != 0U;
  t.toggle = (byte & kTailToggle) != 0U;
  t.transfer_id = static_cast<std::uint8_t>(byte & kTailTransferIdMask);
  return t;
}

std::size_t frame_count(std::size_t payload_size, std::size_t mtu) {
  if (mtu != kClassicMaxLength && mtu != kCanFdMaxLength) return 0;
  const std::size_t per_frame = mtu - 1U;
  if (payload_size <= per_frame) return 1;
  return (payload_size + kCrcSize + per_frame - 1U) / per_frame;
}

namespace {
// Padding bytes the last frame needs so its length is a valid CAN FD length.
std::size_t padding_for(std::size_t payload_size, std::size_t mtu, std::size_t frames) {
  const std::size_t per_frame = mtu - 1U;
  const std::size_t stream = frames == 1 ? payload_size : payload_size + kCrcSize;
  const std::size_t last = stream - (frames - 1U) * per_frame;  // stream bytes in the last frame
  return round_up_frame_length(last + 1U) - (last + 1U);
}
}  // namespace

std::size_t wire_bytes(std::size_t payload_size, std::size_t mtu) {
  const std::size_t frames = frame_count(payload_size, mtu);
  if (frames == 0) return 0;
  const std::size_t stream = frames == 1 ? payload_size : payload_size + kCrcSize;
  return stream + padding_for(payload_size, mtu, frames) + frames;  // + one tail byte per frame
}

TransferSegmenter::TransferSegmenter(const MessageId& id, std::uint8_t transfer_id,
                                     const std::uint8_t* payload, std::size_t payload_size,
                                     std::size_t mtu)
    : can_id_(make_message_can_id(id)),
      transfer_id_(static_cast<std::uint8_t>(transfer_id & kTailTransferIdMask)),
      payload_(payload),
      payload_size_(payload_size),
      mtu_(mtu),
      frames_total_(payload == nullptr && payload_size != 0 ? 0 : frame_count(payload_size, mtu)) {
  if (frames_total_ == 0) return;
  padding_ = padding_for(payload_size_, mtu_, frames_total_);
  if (frames_total_ > 1) {
    crc_ = crc16_ccitt_false(payload_, payload_size_);
    const std::uint8_t zero = 0;
    for (std::size_t i = 0; i < padding_; ++i) crc_ = crc16_ccitt_false(&zero, 1, crc_);
  }
}

bool TransferSegmenter::next(Frame& out) {
  if (frame_index_ >= frames_total_) return false;
  const bool single = frames_total_ == 1;
  const std::size_t stream_size = payload_size_ + padding_ + (single ? 0U : kCrcSize);
  const std::size_t remaining = stream_size - offset_;
  const std::size_t chunk = remaining < mtu_ - 1U ? remaining : mtu_ - 1U;
  out = Frame{};  // padding bytes are the zeros left here
  out.can_id = can_id_;
  // The chunk is payload bytes, then (in the last frames) padding, then the CRC: copied as
  // runs, not tested byte by byte (a camera frame is 3 kB of payload).
  const std::size_t from_payload =
      offset_ < payload_size_ ? (payload_size_ - offset_ < chunk ? payload_size_ - offset_ : chunk) : 0U;
  for (std::size_t i = 0; i < from_payload; ++i) out.data[i] = payload_[offset_ + i];
  if (!single) {
    const std::size_t crc_pos = payload_size_ + padding_;  // stream offset of the CRC's first byte
    for (std::size_t k = 0; k < kCrcSize; ++k) {
      const std::size_t pos = crc_pos + k;
      if (pos >= offset_ && pos < offset_ + chunk) {  // CRC is big-endian on the wire
        out.data[pos - offset_] = static_cast<std::uint8_t>(k == 0 ? crc_ >> 8U : crc_ & 0xFFU);
      }
    }
  }
  offset_ += chunk;
  const bool last = frame_index_ + 1U == frames_total_;
  out.data[chunk] = make_tail(Tail{frame_index_ == 0, last, toggle_, transfer_id_});
  out.size = static_cast<std::uint8_t>(chunk + 1U);
  toggle_ = !toggle_;
  ++frame_index_;
  return true;
}

// ---------------------------------------------------------------------------------------------

RxResult ReassemblerBase::reject(RxResult why) {
  switch (why) {
    case RxResult::NotSubscribed: ++counters_.not_subscribed; break;
    case RxResult::Malformed: ++counters_.malformed; break;
    case RxResult::MissingStart: ++counters_.missing_start; break;
    case RxResult::WrongToggle: ++counters_.wrong_toggle; break;
    case RxResult::Duplicate: ++counters_.duplicate; break;
    case RxResult::CrcError: ++counters_.crc_error; break;
    case RxResult::TimedOut: ++counters_.timed_out; break;
    case RxResult::OutOfSessions: ++counters_.out_of_sessions; break;
    case RxResult::Accepted:
    case RxResult::TransferComplete: break;
  }
  return why;
}

std::uint8_t* ReassemblerBase::buffer_of(const Session& s) const {
  const std::size_t index = static_cast<std::size_t>(&s - sessions_);
  return buffers_ + index * buffer_capacity_;
}

bool ReassemblerBase::subscribe(const Subscription& sub) {
  if (sub_count_ >= max_subs_ || sub.extent > buffer_capacity_ || sub.subject_id > kMaxSubjectId) {
    return false;
  }
  for (std::size_t i = 0; i < sub_count_; ++i) {
    if (subs_[i].subject_id == sub.subject_id) return false;
  }
  subs_[sub_count_++] = sub;
  return true;
}

bool ReassemblerBase::session_expired(const Session& s, std::uint64_t now_us) const {
  const std::uint32_t timeout = subs_[s.sub_index].timeout_us;
  return s.used && now_us > s.start_us && now_us - s.start_us > timeout;
}

std::size_t ReassemblerBase::active_sessions() const {
  std::size_t n = 0;
  for (std::size_t i = 0; i < max_sessions_; ++i) n += sessions_[i].used ? 1U : 0U;
  return n;
}

RxResult ReassemblerBase::accept(const Frame& frame, std::uint64_t now_us, Transfer& out) {
  ++counters_.frames;
  if (frame.size == 0 || !is_valid_frame_length(frame.size)) return reject(RxResult::Malformed);
  MessageId id;
  if (parse_message_can_id(frame.can_id & kCanExtIdMask, id) != IdStatus::Message ||
      (frame.can_id & ~kCanExtIdMask) != 0U) {
    return reject(RxResult::Malformed);
  }
  std::size_t sub_index = max_subs_;
  for (std::size_t i = 0; i < sub_count_; ++i) {
    if (subs_[i].subject_id == id.subject_id) sub_index = i;
  }
  if (sub_index == max_subs_) return reject(RxResult::NotSubscribed);
  const Subscription& sub = subs_[sub_index];
  const Tail tail = parse_tail(frame.data[frame.size - 1U]);
  const std::size_t n = frame.size - 1U;  // transfer bytes in this frame

  Session* s = nullptr;
  for (std::size_t i = 0; i < max_sessions_ && s == nullptr; ++i) {
    Session& c = sessions_[i];
    if (c.used && c.sub_index == sub_index && c.source_node_id == id.source_node_id) s = &c;
  }
  if (s == nullptr) {
    if (!tail.start) return reject(RxResult::MissingStart);
    // A free slot, or one whose (subject, source) has been silent for longer than its
    // subscription's transfer-ID timeout: Cyphal lets such a session go, so stray or departed
    // nodes cannot hold the table forever. Time is the bus's (now_us), never a wall clock.
    for (std::size_t i = 0; i < max_sessions_ && s == nullptr; ++i) {
      if (!sessions_[i].used || session_expired(sessions_[i], now_us)) s = &sessions_[i];
    }
    if (s == nullptr) return reject(RxResult::OutOfSessions);
    *s = Session{};
    s->used = true;
    s->sub_index = static_cast<std::uint8_t>(sub_index);
    s->source_node_id = id.source_node_id;
  }

  // "At the boundary" is still inside the timeout; only strictly older transfers expire.
  const bool timed_out = now_us > s->start_us && now_us - s->start_us > sub.timeout_us;

  if (tail.start) {
    const bool same_id = tail.transfer_id == s->transfer_id;
    if (same_id && !timed_out && (s->in_progress || s->has_last)) return reject(RxResult::Duplicate);
    if (!tail.toggle) return reject(RxResult::WrongToggle);  // a transfer starts with toggle 1
    // A new start abandons any unfinished transfer of this session (its sender moved on).
    s->in_progress = true;
    s->transfer_id = tail.transfer_id;
    s->toggle = true;
    s->crc = kCrcInitial;
    s->received = 0;
    s->start_us = now_us;
    s->priority = id.priority;
  } else {
    if (!s->in_progress || tail.transfer_id != s->transfer_id) return reject(RxResult::MissingStart);
    if (timed_out) {
      s->in_progress = false;
      return reject(RxResult::TimedOut);
    }
    if (tail.toggle != s->toggle) return reject(RxResult::WrongToggle);
  }

  std::uint8_t* buffer = buffer_of(*s);
  // Bytes beyond the buffer are counted but not kept (implicit truncation, below).
  const std::size_t room = s->received < buffer_capacity_ ? buffer_capacity_ - s->received : 0U;
  const std::size_t kept = n < room ? n : room;
  for (std::size_t i = 0; i < kept; ++i) buffer[s->received + i] = frame.data[i];
  s->received += n;
  s->toggle = !s->toggle;

  if (!tail.end) {
    if (tail.start && n == 0) {
      s->in_progress = false;  // a multi-frame transfer cannot start with no bytes
      return reject(RxResult::Malformed);
    }
    s->crc = crc16_ccitt_false(frame.data.data(), n, s->crc);
    return RxResult::Accepted;
  }

  s->in_progress = false;
  s->has_last = true;
  std::size_t size = s->received;
  if (!tail.start) {  // multi-frame: check and strip the CRC
    s->crc = crc16_ccitt_false(frame.data.data(), n, s->crc);
    if (size < kCrcSize) return reject(RxResult::Malformed);
    if (s->crc != 0U) return reject(RxResult::CrcError);
    size -= kCrcSize;
  }
  // Implicit truncation: bytes beyond the extent (e.g. CAN FD padding) are dropped.
  if (size > sub.extent) size = sub.extent;
  out.id = id;
  out.id.priority = s->priority;
  out.transfer_id = s->transfer_id;
  out.timestamp_us = s->start_us;
  out.payload = buffer;
  out.payload_size = size;
  ++counters_.transfers;
  return RxResult::TransferComplete;
}

}  // namespace cfn::proto
