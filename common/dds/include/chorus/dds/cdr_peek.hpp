#pragma once
// The first fields of serialized chorus samples, read from their CDR bytes without decoding
// the arrays (chorus-record's tracker, chorus-mcap-info, and a replay that skips the batches a
// learner already has). Header-only and without Fast DDS: DDS-free tools include it too.
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <optional>

namespace chorus::dds {

/// Reads CDR fields of a serialized payload (after its 4-byte encapsulation header; alignment
/// is relative to the body, as XCDR1 has it).
class CdrPeek {
 public:
  /// Starts at the body of `size` bytes at `data`; not ok() unless it is plain CDR.
  CdrPeek(const unsigned char* data, std::size_t size) : data_(data), size_(size) {
    ok_ = size >= 4 && data[0] == 0 && (data[1] == 0 || data[1] == 1);
    little_ = ok_ && data[1] == 1;
  }
  /// False once a read ran past the end (or the bytes are not CDR).
  bool ok() const { return ok_; }
  /// The next unsigned long long (aligned to 8).
  std::uint64_t u64() { return read(8); }
  /// The next unsigned long (aligned to 4).
  std::uint32_t u32() { return static_cast<std::uint32_t>(read(4)); }
  /// Skips a sequence of `element_size`-byte elements: its length, then the elements aligned
  /// to their size (no alignment when it is empty); returns the length.
  std::uint32_t skip_sequence(std::size_t element_size) {
    const std::uint32_t n = u32();
    if (n == 0) return n;
    pos_ = (pos_ + element_size - 1) / element_size * element_size + n * element_size;
    if (4 + pos_ > size_) ok_ = false;
    return n;
  }
  /// Offset in the payload (header included) of the next field of alignment `n`.
  std::size_t offset(std::size_t n) const { return 4 + (pos_ + n - 1) / n * n; }

 private:
  std::uint64_t read(std::size_t n) {
    pos_ = (pos_ + n - 1) / n * n;
    if (!ok_ || 4 + pos_ + n > size_) {
      ok_ = false;
      return 0;
    }
    std::uint64_t v = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t shift = little_ ? i : n - 1 - i;
      v |= static_cast<std::uint64_t>(data_[4 + pos_ + i]) << (8 * shift);
    }
    pos_ += n;
    return v;
  }
  const unsigned char* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
  bool ok_ = false;
  bool little_ = true;
};

/// First fields of a TransitionBatch, read from its CDR payload without decoding the arrays.
struct BatchHeader {
  std::uint64_t actor_id = 0;
  std::uint32_t epoch = 0;
  std::uint64_t first_seq = 0;
  std::uint64_t steps = 0;
};

/// Reads the header of a serialized TransitionBatch (encapsulation + XCDR1, either byte
/// order); nullopt when the bytes are too short or not CDR.
inline std::optional<BatchHeader> peek_batch(const unsigned char* data, std::size_t size) {
  CdrPeek in(data, size);
  BatchHeader h;
  h.actor_id = in.u64();
  h.epoch = in.u32();
  h.first_seq = in.u64();
  const std::uint32_t observation_dim = in.u32();
  in.u32();  // action_dim
  in.u32();  // num_rewards
  const std::uint32_t observations = in.u32();
  if (!in.ok() || observation_dim == 0) return std::nullopt;
  h.steps = observations / observation_dim;
  return h;
}

/// Offset in the payload of a serialized TransitionBatch's last field, the raw signals (where
/// its sequence length is); nullopt when the bytes end before it (an older build's batch, or
/// not CDR).
inline std::optional<std::size_t> batch_signals_offset(const unsigned char* data, std::size_t size) {
  CdrPeek in(data, size);
  in.u64();  // actor_id
  in.u32();  // epoch
  in.u64();  // first_seq
  for (int i = 0; i < 3; ++i) in.u32();  // observation_dim, action_dim, num_rewards
  for (std::size_t element : {8, 8, 8, 4, 4, 8}) in.skip_sequence(element);  // observations .. rewards
  const std::size_t at = in.offset(4);
  if (!in.ok() || at + 4 > size) return std::nullopt;
  return at;
}

/// The fields of a serialized EndOfStream; nullopt when the bytes do not hold one.
struct EndOfStreamFields {
  std::uint64_t actor_id = 0;
  std::uint32_t epoch = 0;
  std::uint64_t total_steps = 0;
};

/// Reads a serialized EndOfStream.
inline std::optional<EndOfStreamFields> peek_end_of_stream(const unsigned char* data, std::size_t size) {
  CdrPeek in(data, size);
  EndOfStreamFields e;
  e.actor_id = in.u64();
  e.epoch = in.u32();
  e.total_steps = in.u64();
  if (!in.ok()) return std::nullopt;
  return e;
}

}  // namespace chorus::dds
