// Fixed-point numbers of the flight-control core.
//
// fx::Q16 is Q15.16: a signed 32-bit integer holding value * 2^16.
//   range      [-32768, 32767.99998474] (raw INT32_MIN .. INT32_MAX)
//   resolution 2^-16 = 1.52587890625e-5
// That covers every physical quantity of the core with margin: speeds of 30 m/s, 4 g = 39.2 m/s^2,
// angular rates of 35 rad/s (2000 deg/s), angles in radians, times in seconds up to 9 hours.
//
// Arithmetic policy (the same for every operation, so results are bit-exact on every target):
//   * add, sub, neg, mul and div saturate at the range limits instead of wrapping;
//   * mul and div (and from_ratio/from_milli) round to nearest, ties away from zero
//     (e.g. -2.5 LSB -> -3 LSB, +2.5 LSB -> +3 LSB);
//   * division by zero saturates: x/0 is max() for x > 0, lowest() for x < 0, and 0 for 0/0;
//   * there is no implicit conversion from or to int: use from_int/from_raw/raw/to_int_round.
#pragma once

#include <cstdint>
#include <limits>

namespace cfn::fx {

namespace detail {

// Saturates a 64-bit intermediate to the int32 range.
constexpr std::int32_t saturate_i32(std::int64_t v) {
  if (v > std::numeric_limits<std::int32_t>::max()) return std::numeric_limits<std::int32_t>::max();
  if (v < std::numeric_limits<std::int32_t>::min()) return std::numeric_limits<std::int32_t>::min();
  return static_cast<std::int32_t>(v);
}

// v / 2^shift rounded to nearest, ties away from zero. |v| must be < 2^62 (every product of two
// int32 values is), so the negation below cannot overflow.
constexpr std::int64_t round_shift(std::int64_t v, int shift) {
  if (shift <= 0) return v;
  const std::int64_t half = std::int64_t{1} << (shift - 1);
  if (v >= 0) return (v + half) >> shift;
  return -((-v + half) >> shift);
}

// num / den rounded to nearest, ties away from zero. den != 0, |num| and |den| < 2^62.
constexpr std::int64_t round_div(std::int64_t num, std::int64_t den) {
  const bool negative = (num < 0) != (den < 0);
  const std::int64_t n = num < 0 ? -num : num;
  const std::int64_t d = den < 0 ? -den : den;
  const std::int64_t q = (n + d / 2) / d;
  return negative ? -q : q;
}

}  // namespace detail

class Q16 {
 public:
  static constexpr int kFractionBits = 16;
  static constexpr std::int32_t kOneRaw = std::int32_t{1} << kFractionBits;

  constexpr Q16() = default;

  static constexpr Q16 from_raw(std::int32_t raw) { return Q16(raw); }
  // Saturates when |v| > 32767.
  static constexpr Q16 from_int(std::int32_t v) {
    return Q16(detail::saturate_i32(static_cast<std::int64_t>(v) * kOneRaw));
  }
  // num / den, rounded; den == 0 saturates like operator/.
  static constexpr Q16 from_ratio(std::int32_t num, std::int32_t den) {
    if (den == 0) return saturated_sign(num);
    return Q16(detail::saturate_i32(
        detail::round_div(static_cast<std::int64_t>(num) * kOneRaw, static_cast<std::int64_t>(den))));
  }
  // milli / 1000, rounded (e.g. from_milli(-2500) == -2.5).
  static constexpr Q16 from_milli(std::int32_t milli) { return from_ratio(milli, 1000); }

  static constexpr Q16 zero() { return Q16(0); }
  static constexpr Q16 one() { return Q16(kOneRaw); }
  static constexpr Q16 max() { return Q16(std::numeric_limits<std::int32_t>::max()); }
  static constexpr Q16 lowest() { return Q16(std::numeric_limits<std::int32_t>::min()); }
  static constexpr Q16 epsilon() { return Q16(1); }

  constexpr std::int32_t raw() const { return raw_; }
  // Nearest integer, ties away from zero.
  constexpr std::int32_t to_int_round() const {
    return static_cast<std::int32_t>(detail::round_shift(raw_, kFractionBits));
  }
  // Value * 1000 rounded (telemetry in milli-units).
  constexpr std::int32_t to_milli() const {
    return detail::saturate_i32(detail::round_shift(static_cast<std::int64_t>(raw_) * 1000, kFractionBits));
  }

  friend constexpr Q16 operator+(Q16 a, Q16 b) {
    return Q16(detail::saturate_i32(static_cast<std::int64_t>(a.raw_) + b.raw_));
  }
  friend constexpr Q16 operator-(Q16 a, Q16 b) {
    return Q16(detail::saturate_i32(static_cast<std::int64_t>(a.raw_) - b.raw_));
  }
  friend constexpr Q16 operator-(Q16 a) { return Q16(detail::saturate_i32(-static_cast<std::int64_t>(a.raw_))); }
  friend constexpr Q16 operator*(Q16 a, Q16 b) {
    return Q16(detail::saturate_i32(
        detail::round_shift(static_cast<std::int64_t>(a.raw_) * b.raw_, kFractionBits)));
  }
  friend constexpr Q16 operator/(Q16 a, Q16 b) {
    if (b.raw_ == 0) return saturated_sign(a.raw_);
    return Q16(detail::saturate_i32(
        detail::round_div(static_cast<std::int64_t>(a.raw_) * kOneRaw, static_cast<std::int64_t>(b.raw_))));
  }
  constexpr Q16& operator+=(Q16 b) { return *this = *this + b; }
  constexpr Q16& operator-=(Q16 b) { return *this = *this - b; }
  constexpr Q16& operator*=(Q16 b) { return *this = *this * b; }
  constexpr Q16& operator/=(Q16 b) { return *this = *this / b; }

  friend constexpr bool operator==(Q16 a, Q16 b) { return a.raw_ == b.raw_; }
  friend constexpr bool operator!=(Q16 a, Q16 b) { return a.raw_ != b.raw_; }
  friend constexpr bool operator<(Q16 a, Q16 b) { return a.raw_ < b.raw_; }
  friend constexpr bool operator<=(Q16 a, Q16 b) { return a.raw_ <= b.raw_; }
  friend constexpr bool operator>(Q16 a, Q16 b) { return a.raw_ > b.raw_; }
  friend constexpr bool operator>=(Q16 a, Q16 b) { return a.raw_ >= b.raw_; }

 private:
  constexpr explicit Q16(std::int32_t raw) : raw_(raw) {}
  static constexpr Q16 saturated_sign(std::int32_t num) {
    if (num > 0) return max();
    if (num < 0) return lowest();
    return zero();
  }
  std::int32_t raw_ = 0;
};

constexpr Q16 abs(Q16 v) { return v < Q16::zero() ? -v : v; }
constexpr Q16 min(Q16 a, Q16 b) { return a < b ? a : b; }
constexpr Q16 max(Q16 a, Q16 b) { return a < b ? b : a; }
constexpr Q16 clamp(Q16 v, Q16 lo, Q16 hi) { return v < lo ? lo : (hi < v ? hi : v); }

}  // namespace cfn::fx
