// Cyphal/CAN v1.0 transport layer for message transfers: the 29-bit CAN identifier, the tail
// byte, CAN FD frame lengths and padding, the transfer CRC, a segmenter that turns one transfer
// into frames and a fixed-capacity reassembler that turns frames back into transfers.
//
// Freestanding (firmware rules): no heap, no float, no exceptions, bounded loops.
// Units: timestamps are simulated microseconds (uint64_t). Sizes are bytes.
//
// Only message transfers are produced or accepted (service frames and anonymous frames are
// rejected as "not a message"), which is all the SIL uses. The wire layout follows the Cyphal
// Specification v1.0, section 4.2 (CAN transport):
//   CAN ID  bits 28..26 priority, 25 = 0 (message), 24 = 0 (not anonymous), 23 = 0 (reserved),
//           22..21 = 1 1 (reserved, transmitted as 1 for v0 compatibility), 20..8 subject-ID,
//           7 = 0 (reserved), 6..0 source node-ID.
//   tail    bit 7 start of transfer, 6 end of transfer, 5 toggle (1 in the first frame of a
//           transfer, alternating after), 4..0 transfer-ID (mod 32).
//   multi-frame transfers append CRC-16/CCITT-FALSE of (payload + padding), most significant
//   byte first; padding zeros fill the last frame up to a valid CAN FD length and come before
//   the CRC (single-frame: before the tail byte).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace cfn::proto {

// ---------------------------------------------------------------------------------------------
// CAN frames

constexpr std::size_t kCanFdMaxLength = 64;    // bytes of data in a CAN FD frame
constexpr std::size_t kClassicMaxLength = 8;   // bytes of data in a Classic CAN frame
constexpr std::uint32_t kCanExtIdMask = 0x1FFFFFFFU;

// One CAN (FD) data frame with an extended identifier. `size` is the data length in bytes and
// is always a valid CAN FD length (0..8, 12, 16, 20, 24, 32, 48, 64) when built by this code.
struct Frame {
  std::uint32_t can_id = 0;                    // 29-bit extended identifier
  std::uint8_t size = 0;                       // data length in bytes
  std::array<std::uint8_t, kCanFdMaxLength> data{};
};

// DLC code (0..15) -> data length in bytes; codes above 15 give 0.
std::uint8_t dlc_to_length(std::uint8_t dlc);
// Data length in bytes -> DLC code; lengths that are not valid CAN FD lengths give 0xFF.
std::uint8_t length_to_dlc(std::size_t length);
// The smallest valid CAN FD frame length >= `length`; 0xFF if `length` > 64.
std::uint8_t round_up_frame_length(std::size_t length);
// True if `length` is one of 0..8, 12, 16, 20, 24, 32, 48, 64.
bool is_valid_frame_length(std::size_t length);

// ---------------------------------------------------------------------------------------------
// Transfer CRC: CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection, no final xor).
// Feeding a message followed by its CRC (big-endian) gives 0 (the residue).

constexpr std::uint16_t kCrcInitial = 0xFFFFU;
std::uint16_t crc16_ccitt_false(const std::uint8_t* data, std::size_t size,
                                std::uint16_t crc = kCrcInitial);

// ---------------------------------------------------------------------------------------------
// Identifiers

enum class Priority : std::uint8_t {
  Exceptional = 0, Immediate = 1, Fast = 2, High = 3, Nominal = 4, Low = 5, Slow = 6, Optional = 7
};

constexpr std::uint16_t kMaxSubjectId = 8191;  // 13 bits
constexpr std::uint8_t kMaxNodeId = 127;       // 7 bits
constexpr std::uint8_t kTransferIdModulo = 32; // 5 bits

struct MessageId {
  Priority priority = Priority::Nominal;
  std::uint16_t subject_id = 0;
  std::uint8_t source_node_id = 0;
};

// The 29-bit CAN ID of a message frame. Out-of-range subject or node IDs are masked; callers
// pass constants from the catalog.
std::uint32_t make_message_can_id(const MessageId& id);

enum class IdStatus : std::uint8_t {
  Message,        // a non-anonymous message frame, fields filled in
  Service,        // bit 25 set: a service request/response (not used here)
  Anonymous,      // bit 24 set: anonymous message (not used here)
  ReservedBitSet, // bit 23 or bit 7 set: not a valid Cyphal v1.0 frame
};
IdStatus parse_message_can_id(std::uint32_t can_id, MessageId& out);

// Tail byte
struct Tail {
  bool start = false;
  bool end = false;
  bool toggle = false;
  std::uint8_t transfer_id = 0;  // 0..31
};
std::uint8_t make_tail(const Tail& tail);
Tail parse_tail(std::uint8_t byte);

// Per-subject transfer-ID counter of a publisher (wraps at 32).
class TransferIdCounter {
 public:
  // The transfer-ID to use for the next transfer; advances the counter.
  std::uint8_t next() {
    const std::uint8_t id = next_;
    next_ = static_cast<std::uint8_t>((next_ + 1U) % kTransferIdModulo);
    return id;
  }
  std::uint8_t peek() const { return next_; }

 private:
  std::uint8_t next_ = 0;
};

// ---------------------------------------------------------------------------------------------
// Transmit: segment one transfer into frames.

// Number of frames a payload of `size` bytes takes at `mtu` (8 or 64) bytes per frame.
std::size_t frame_count(std::size_t payload_size, std::size_t mtu);
// Total bytes on the wire (sum of frame lengths incl. tail, CRC and padding).
std::size_t wire_bytes(std::size_t payload_size, std::size_t mtu);

// Produces the frames of one transfer in order. The payload must outlive the segmenter.
//   TransferSegmenter seg(id, tid, payload, size, 64);
//   Frame f; while (seg.next(f)) bus.send(f);
class TransferSegmenter {
 public:
  // `mtu` must be 8 (Classic CAN) or 64 (CAN FD); any other value yields no frames.
  TransferSegmenter(const MessageId& id, std::uint8_t transfer_id, const std::uint8_t* payload,
                    std::size_t payload_size, std::size_t mtu);
  // Writes the next frame; false when the transfer is complete (or the MTU was invalid).
  bool next(Frame& out);
  std::size_t frames_total() const { return frames_total_; }

 private:
  std::uint32_t can_id_;
  std::uint8_t transfer_id_;
  const std::uint8_t* payload_;
  std::size_t payload_size_;
  std::size_t mtu_;
  std::size_t frames_total_;
  std::size_t frame_index_ = 0;
  std::size_t offset_ = 0;       // bytes of the (payload + padding + CRC) stream emitted
  std::size_t padding_ = 0;      // zero bytes between payload and CRC (multi-frame)
  std::uint16_t crc_ = kCrcInitial;
  bool toggle_ = true;
};

// ---------------------------------------------------------------------------------------------
// Receive: reassemble frames into transfers.

// Outcome of offering one frame to the reassembler. Everything except Accepted and
// TransferComplete means the frame was dropped; each kind has its own counter.
enum class RxResult : std::uint8_t {
  Accepted,          // a frame of a multi-frame transfer in progress
  TransferComplete,  // `out` holds a whole transfer
  NotSubscribed,     // a valid message frame on a subject nobody subscribed to
  Malformed,         // empty frame (no tail byte), invalid length, or not a message frame
  MissingStart,      // continuation frame without a transfer in progress
  WrongToggle,       // toggle bit out of sequence (includes a repeated frame)
  Duplicate,         // start of a transfer whose transfer-ID was just completed
  CrcError,          // multi-frame transfer with a bad CRC
  TimedOut,          // continuation frame of a transfer older than the timeout
  OutOfSessions,     // no free session slot for a new (subject, source node); a slot is
                     // free again once its session has been silent past the transfer timeout
};

struct RxCounters {
  std::uint32_t frames = 0;
  std::uint32_t transfers = 0;
  std::uint32_t not_subscribed = 0;
  std::uint32_t malformed = 0;
  std::uint32_t missing_start = 0;
  std::uint32_t wrong_toggle = 0;
  std::uint32_t duplicate = 0;
  std::uint32_t crc_error = 0;
  std::uint32_t timed_out = 0;
  std::uint32_t out_of_sessions = 0;
  std::uint32_t truncated = 0;  // transfers longer than the extent (delivered, cut to extent)
};

// A completed transfer. `payload` points into the reassembler's own buffer and stays valid
// until the next call to accept().
struct Transfer {
  MessageId id{};
  std::uint8_t transfer_id = 0;
  std::uint64_t timestamp_us = 0;   // time of the first frame
  const std::uint8_t* payload = nullptr;
  std::size_t payload_size = 0;     // after implicit truncation to the extent
};

struct Subscription {
  std::uint16_t subject_id = 0;
  std::uint16_t extent = 0;          // bytes kept; longer payloads (padding) are truncated
  std::uint32_t timeout_us = 0;      // transfer-ID timeout
};

// Size-erased reassembler state so the logic is compiled once (ETL style); use Reassembler<>.
class ReassemblerBase {
 public:
  RxResult accept(const Frame& frame, std::uint64_t now_us, Transfer& out);
  // Registers a subject; false if the table is full, the subject is already registered or the
  // extent exceeds the buffer capacity.
  bool subscribe(const Subscription& sub);
  const RxCounters& counters() const { return counters_; }
  std::size_t active_sessions() const;

  struct Session {
    bool used = false;
    bool in_progress = false;
    bool has_last = false;
    bool toggle = true;                // expected toggle of the next frame
    std::uint8_t source_node_id = 0;
    std::uint8_t sub_index = 0;
    std::uint8_t transfer_id = 0;      // of the transfer in progress or last completed
    std::uint16_t crc = kCrcInitial;
    std::uint64_t start_us = 0;        // first frame of the current/last transfer
    std::size_t received = 0;          // payload bytes received (incl. padding and CRC)
    Priority priority = Priority::Nominal;
  };

 protected:
  ReassemblerBase(Subscription* subs, std::size_t max_subs, Session* sessions,
                  std::size_t max_sessions, std::uint8_t* buffers, std::size_t buffer_capacity)
      : subs_(subs), max_subs_(max_subs), sessions_(sessions), max_sessions_(max_sessions),
        buffers_(buffers), buffer_capacity_(buffer_capacity) {}

 private:
  RxResult reject(RxResult why);
  std::uint8_t* buffer_of(const Session& s) const;
  // Silent for longer than its subscription's transfer-ID timeout (strictly, as for transfers).
  bool session_expired(const Session& s, std::uint64_t now_us) const;

  Subscription* subs_;
  std::size_t max_subs_;
  std::size_t sub_count_ = 0;
  Session* sessions_;
  std::size_t max_sessions_;
  std::uint8_t* buffers_;
  std::size_t buffer_capacity_;   // per session, bytes
  RxCounters counters_{};
};

template <std::size_t MaxSubjects, std::size_t MaxSessions, std::size_t MaxExtent>
struct ReassemblerStorage {
  std::array<Subscription, MaxSubjects> subs_{};
  std::array<ReassemblerBase::Session, MaxSessions> sessions_{};
  std::array<std::uint8_t, MaxSessions * MaxExtent> buffers_{};
};

// Reassembler for up to MaxSubjects subscriptions and MaxSessions concurrent (subject, source)
// sessions, each buffering up to MaxExtent payload bytes. All storage is inside the object
// (the storage base is constructed before the logic base that points into it).
template <std::size_t MaxSubjects, std::size_t MaxSessions, std::size_t MaxExtent>
class Reassembler : private ReassemblerStorage<MaxSubjects, MaxSessions, MaxExtent>,
                    public ReassemblerBase {
  static_assert(MaxSubjects > 0 && MaxSubjects <= 255, "subscription table size");
  static_assert(MaxSessions > 0, "at least one session");
  static_assert(MaxExtent > 0 && MaxExtent <= 65535, "extent fits in a uint16_t");
  using Storage = ReassemblerStorage<MaxSubjects, MaxSessions, MaxExtent>;

 public:
  Reassembler()
      : Storage(), ReassemblerBase(Storage::subs_.data(), MaxSubjects, Storage::sessions_.data(),
                                   MaxSessions, Storage::buffers_.data(), MaxExtent) {}
  Reassembler(const Reassembler&) = delete;  // the base holds pointers into this object
  Reassembler& operator=(const Reassembler&) = delete;
};

}  // namespace cfn::proto
