#include "firmware/core/nn/kernels.hpp"

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__ARM_FEATURE_DSP)
// GCC 12's AVX-512 intrinsics start some results from a self-initialised "undefined" vector,
// which -Wmaybe-uninitialized reports inside the header (GCC PR 105593): quiet for the header.
#if !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <immintrin.h>  // host only: the VNNI loops' vpdpbusd
#if !defined(__clang__)
#pragma GCC diagnostic pop
#endif
#endif

namespace cfn::nn {
namespace {

constexpr int32_t kInt8Min = -128;
constexpr int32_t kInt8Max = 127;

bool dimension_ok(int32_t d) { return d > 0 && d <= kMaxDimension; }
bool zero_point_ok(int32_t zp) { return zp >= kInt8Min && zp <= kInt8Max; }

// Adds the bias after the products so that a huge bias saturates instead of wrapping; the
// products alone cannot overflow: check_layer rejects shapes whose bound exceeds int32.
[[maybe_unused]] int32_t add_saturating(int32_t a, int32_t b) {  // QADD on the M7
  const int64_t s = int64_t{a} + int64_t{b};
  if (s > std::numeric_limits<int32_t>::max()) return std::numeric_limits<int32_t>::max();
  if (s < std::numeric_limits<int32_t>::min()) return std::numeric_limits<int32_t>::min();
  return static_cast<int32_t>(s);
}

// The output stage of one layer: bias, requantization, zero point, ReLU floor, int8 clamp. A
// local copy of the constants' pointers (a store through int8_t* may alias any object, so
// fields read through QuantizedLayer& would be reloaded after every output byte).
struct OutputStage {
  const int32_t* bias;
  const int32_t* multiplier;
  const int32_t* shift;
  int32_t zero_point;
  int32_t activation_min;

  __attribute__((always_inline)) int8_t operator()(int32_t acc, int32_t channel) const {
#if defined(__ARM_FEATURE_DSP)
    // The same arithmetic in M7 instructions: QADD for the saturating bias, one SMULL for the
    // high multiply (round(a b / 2^31), ties up, is floor((a b + 2^30) / 2^31)), SSAT clamps.
    int32_t sum;
    __asm__("qadd %0, %1, %2" : "=r"(sum) : "r"(acc), "r"(bias[channel]));
    const int32_t sh = shift[channel];
    const int32_t m = multiplier[channel];
    int32_t v;
    if (sh > 0) {
      v = requantize(sum, m, sh);
    } else {
      const int32_t high = (sum == std::numeric_limits<int32_t>::min() && m == std::numeric_limits<int32_t>::min())
                               ? std::numeric_limits<int32_t>::max()
                               : static_cast<int32_t>((int64_t{sum} * m + (int64_t{1} << 30)) >> 31);
      v = rounding_divide_by_pot(high, -sh);
    }
    // ssat #11 ([-1024, 1023]) gives the same final int8 as the +-1024 clamp below: any v past
    // +-1023 ends at the int8 limit after adding a zero point in [-128, 127].
    __asm__("ssat %0, #11, %1" : "=r"(v) : "r"(v));
    v += zero_point;
    if (v < activation_min) v = activation_min;
    __asm__("ssat %0, #8, %1" : "=r"(v) : "r"(v));
    return static_cast<int8_t>(v);
#else
    int32_t v = requantize(add_saturating(acc, bias[channel]), multiplier[channel], shift[channel]);
    // Adding the zero point cannot overflow: |v| <= 2^31 - 1 only when acc is huge, so clamp
    // v first to a range where the sum is exact.
    if (v > 1024) v = 1024;
    if (v < -1024) v = -1024;
    v += zero_point;
    if (v < activation_min) v = activation_min;
    if (v > kInt8Max) v = kInt8Max;
    return static_cast<int8_t>(v);
#endif
  }
};

OutputStage output_stage(const spec::Layer& layer, const QuantizedLayer& q) {
  return OutputStage{q.bias, q.multiplier, q.shift, q.output_zero_point,
                     layer.relu ? q.output_zero_point : kInt8Min};
}

#if !defined(__ARM_FEATURE_DSP)
// On x86-64 the host's layer loops are compiled twice, for the baseline (SSE2) and for AVX2,
// and each call takes the AVX2 build when the CPU has it (set_host_kernels can cap the
// choice, so that tests check each build on any machine that runs it). The sums are exact
// integers, so every build gives the same bits and flights stay identical across machines.
//
// A third build, VNNI (AVX-512's vpdpbusd: four uint8 x int8 products summed into each int32
// lane), takes the layers whose inputs all lie at or above their zero point (every layer that
// follows a ReLU, and the camera's frame): x - zero_point is then a byte in [0, 255], the
// instruction's unsigned operand, and the weights are its signed one as they are stored. Its
// sums are the same exact integers as well.
#if defined(__x86_64__) && defined(__GNUC__)
#define CFN_HOST_AVX2 1
HostKernels g_cap = HostKernels::Auto;  // set_host_kernels: Auto, or the most a call may use
bool use_avx2() { return g_cap != HostKernels::Baseline && __builtin_cpu_supports("avx2"); }
bool cpu_has_vnni() {
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
         __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512vnni");
}
bool use_vnni() { return g_cap == HostKernels::Auto && cpu_has_vnni(); }
#endif

// The host's output stage over a run of channels, written without branches so that the
// compiler vectorises it (with AVX2: vpsravd for the shifts; the 64-bit products come out as
// vpmuludq sequences, GCC 12 not finding vpmuldq). It gives OutputStage's value for a layer
// whose shifts are all <= 0 and whose multipliers are not INT32_MIN (channels_vectorisable
// checks; the trained models are so): the saturating bias as 32-bit lane arithmetic, the high
// multiply as floor((s m + 2^30) / 2^31) (gemmlowp's rounding, see the M7 branch above), the
// rounding right shift with gemmlowp's ties away from zero.
bool channels_vectorisable(const QuantizedLayer& q, int32_t out_c) {
  for (int32_t c = 0; c < out_c; ++c) {
    if (q.shift[c] > 0 || q.multiplier[c] == std::numeric_limits<int32_t>::min()) return false;
  }
  return true;
}

constexpr int32_t kEmitChunk = 64;  // channels whose sums are held before their output stage

// The vectorised output stage of `count` <= kMax sums, each with its own channel's parameters.
template <int32_t kMax>
__attribute__((always_inline)) inline void emit_lanes(const int32_t* __restrict bias, const int32_t* __restrict multiplier,
                                                      const int32_t* __restrict shift, int32_t zero_point,
                                                      int32_t activation_min, const int32_t* acc, int32_t count, int8_t* dst) {
  // In two loops, the int32 arithmetic and then the narrowing to int8: one loop over both
  // would be vectorised for the int8 stores' width, unpacking every lane to 64 bits.
  int32_t values[static_cast<std::size_t>(kMax)];
  for (int32_t i = 0; i < count; ++i) {
    const int32_t a = acc[i];
    const int32_t b = bias[i];
    const int32_t wrapped = static_cast<int32_t>(static_cast<uint32_t>(a) + static_cast<uint32_t>(b));
    const bool overflow = ((a ^ wrapped) & (b ^ wrapped)) < 0;  // a, b of one sign, the sum of the other
    const int32_t sum = overflow ? (a < 0 ? std::numeric_limits<int32_t>::min() : std::numeric_limits<int32_t>::max())
                                 : wrapped;
    const int32_t high =
        static_cast<int32_t>((int64_t{sum} * int64_t{multiplier[i]} + (int64_t{1} << 30)) >> 31);
    const int32_t e = -shift[i];  // [0, 31]
    const uint32_t mask = (uint32_t{1} << static_cast<uint32_t>(e)) - 1U;
    const uint32_t remainder = static_cast<uint32_t>(high) & mask;
    const uint32_t threshold = (mask >> 1) + (high < 0 ? 1U : 0U);
    int32_t v = (high >> e) + (remainder > threshold ? 1 : 0);
    v = v > 1024 ? 1024 : v;
    v = v < -1024 ? -1024 : v;
    v += zero_point;
    v = v < activation_min ? activation_min : v;
    v = v > kInt8Max ? kInt8Max : v;
    values[i] = v;
  }
  for (int32_t i = 0; i < count; ++i) dst[i] = static_cast<int8_t>(values[i]);
}

#if defined(CFN_HOST_AVX2)
// emit_lanes in AVX2 words, eight channels at a time, for the AVX2 build: the same arithmetic,
// with the signed high multiply as vpmuldq (GCC's vectoriser emits an unsigned vpmuludq
// sequence with sign corrections for it). AVX2 has no 64-bit arithmetic shift, but only the
// low 32 bits of (s m + 2^30) >> 31 are kept, and those are the same for a logical shift.
// Out of line: it is called from loop bodies that are built for both the baseline and AVX2.
__attribute__((target("avx2"), noinline)) void emit_lanes_avx2(const int32_t* bias, const int32_t* multiplier,
                                                               const int32_t* shift, int32_t zero_point,
                                                               int32_t activation_min, const int32_t* acc,
                                                               int32_t count, int8_t* dst) {
  const __m256i zero = _mm256_setzero_si256(), one = _mm256_set1_epi32(1);
  const __m256i int_max = _mm256_set1_epi32(std::numeric_limits<int32_t>::max());
  const __m256i round = _mm256_set1_epi64x(int64_t{1} << 30);
  const __m256i lo = _mm256_set1_epi32(-1024), hi = _mm256_set1_epi32(1024);
  const __m256i zp = _mm256_set1_epi32(zero_point), floor = _mm256_set1_epi32(activation_min);
  const __m256i top = _mm256_set1_epi32(kInt8Max);
  int32_t i = 0;
  for (; i + 8 <= count; i += 8) {
    const __m256i a = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(acc + i));
    const __m256i b = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(bias + i));
    const __m256i m = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(multiplier + i));
    const __m256i e = _mm256_sub_epi32(zero, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(shift + i)));
    const __m256i wrapped = _mm256_add_epi32(a, b);
    const __m256i overflow =
        _mm256_srai_epi32(_mm256_and_si256(_mm256_xor_si256(a, wrapped), _mm256_xor_si256(b, wrapped)), 31);
    const __m256i saturated = _mm256_xor_si256(int_max, _mm256_srai_epi32(a, 31));  // INT32_MIN for a < 0
    const __m256i sum = _mm256_blendv_epi8(wrapped, saturated, overflow);
    const __m256i even = _mm256_srli_epi64(_mm256_add_epi64(_mm256_mul_epi32(sum, m), round), 31);
    const __m256i odd = _mm256_srli_epi64(
        _mm256_add_epi64(_mm256_mul_epi32(_mm256_srli_epi64(sum, 32), _mm256_srli_epi64(m, 32)), round), 31);
    const __m256i high = _mm256_blend_epi32(even, _mm256_slli_epi64(odd, 32), 0xAA);
    const __m256i mask = _mm256_sub_epi32(_mm256_sllv_epi32(one, e), one);
    const __m256i remainder = _mm256_and_si256(high, mask);
    const __m256i threshold = _mm256_add_epi32(_mm256_srli_epi32(mask, 1), _mm256_srli_epi32(high, 31));
    // remainder <= mask and threshold <= mask / 2 + 1, mask < 2^31: a signed compare is exact.
    const __m256i up = _mm256_cmpgt_epi32(remainder, threshold);
    __m256i v = _mm256_sub_epi32(_mm256_srav_epi32(high, e), up);  // up is -1 where true
    v = _mm256_max_epi32(_mm256_min_epi32(v, hi), lo);
    v = _mm256_add_epi32(v, zp);
    v = _mm256_min_epi32(_mm256_max_epi32(v, floor), top);
    // Eight values in [-128, 127] to bytes: the packs saturate nothing.
    const __m256i words = _mm256_packs_epi32(v, v);
    const __m256i bytes = _mm256_packs_epi16(words, words);
    const __m128i eight = _mm_unpacklo_epi32(_mm256_castsi256_si128(bytes), _mm256_extracti128_si256(bytes, 1));
    _mm_storel_epi64(reinterpret_cast<__m128i*>(dst + i), eight);
  }
  if (i < count) emit_lanes<8>(bias + i, multiplier + i, shift + i, zero_point, activation_min, acc + i, count - i, dst + i);
}

// The VNNI build's target (see use_vnni and the VNNI section below).
#define CFN_VNNI_TARGET __attribute__((target("avx2,avx512f,avx512bw,avx512vl,avx512vnni")))

// emit_lanes in AVX-512 words, sixteen channels at a time, for the VNNI build: the same
// arithmetic, written with the instructions GCC does not find for it (vpmuldq for the signed
// high multiply, vpsraq for its 64-bit shift, vpmovdb for the narrowing). Lane by lane:
// the saturating bias, floor((s m + 2^30) / 2^31) (fits int32: channels_vectorisable excludes
// the one multiplier that could overflow), the rounding right shift with ties away from zero,
// the clamps and the zero point.
CFN_VNNI_TARGET inline void emit_lanes_vnni(const int32_t* bias, const int32_t* multiplier, const int32_t* shift,
                                            int32_t zero_point, int32_t activation_min, const int32_t* acc, int32_t count,
                                            int8_t* dst) {
  const __m512i zero = _mm512_setzero_si512(), one = _mm512_set1_epi32(1);
  const __m512i int_max = _mm512_set1_epi32(std::numeric_limits<int32_t>::max());
  const __m512i round = _mm512_set1_epi64(int64_t{1} << 30);
  const __m512i lo = _mm512_set1_epi32(-1024), hi = _mm512_set1_epi32(1024);
  const __m512i zp = _mm512_set1_epi32(zero_point), floor = _mm512_set1_epi32(activation_min);
  const __m512i top = _mm512_set1_epi32(kInt8Max);
  for (int32_t i = 0; i < count; i += 16) {
    const __mmask16 lanes = count - i >= 16 ? __mmask16{0xFFFF} : static_cast<__mmask16>((1U << (count - i)) - 1U);
    const __m512i a = _mm512_maskz_loadu_epi32(lanes, acc + i);
    const __m512i b = _mm512_maskz_loadu_epi32(lanes, bias + i);
    const __m512i m = _mm512_maskz_loadu_epi32(lanes, multiplier + i);
    const __m512i e = _mm512_sub_epi32(zero, _mm512_maskz_loadu_epi32(lanes, shift + i));  // [0, 31]
    const __m512i wrapped = _mm512_add_epi32(a, b);
    const __mmask16 overflow =
        _mm512_cmplt_epi32_mask(_mm512_and_si512(_mm512_xor_si512(a, wrapped), _mm512_xor_si512(b, wrapped)), zero);
    const __m512i saturated = _mm512_xor_si512(int_max, _mm512_srai_epi32(a, 31));  // INT32_MIN for a < 0
    const __m512i sum = _mm512_mask_blend_epi32(overflow, wrapped, saturated);
    const __m512i even = _mm512_srai_epi64(_mm512_add_epi64(_mm512_mul_epi32(sum, m), round), 31);
    const __m512i odd = _mm512_srai_epi64(
        _mm512_add_epi64(_mm512_mul_epi32(_mm512_srli_epi64(sum, 32), _mm512_srli_epi64(m, 32)), round), 31);
    const __m512i high = _mm512_mask_blend_epi32(__mmask16{0xAAAA}, even, _mm512_slli_epi64(odd, 32));
    const __m512i mask = _mm512_sub_epi32(_mm512_sllv_epi32(one, e), one);
    const __m512i remainder = _mm512_and_si512(high, mask);
    const __m512i threshold = _mm512_add_epi32(_mm512_srli_epi32(mask, 1), _mm512_srli_epi32(high, 31));
    __m512i v = _mm512_srav_epi32(high, e);
    v = _mm512_mask_add_epi32(v, _mm512_cmpgt_epu32_mask(remainder, threshold), v, one);
    v = _mm512_max_epi32(_mm512_min_epi32(v, hi), lo);
    v = _mm512_add_epi32(v, zp);
    v = _mm512_min_epi32(_mm512_max_epi32(v, floor), top);
    _mm512_mask_cvtepi32_storeu_epi8(dst + i, lanes, v);
  }
}
#endif

// The layer loops' builds on the host: which output stage a loop body inlined into a build
// calls (Vnni: the loops of the VNNI section below).
enum class Build : uint8_t { Baseline, Avx2, Vnni };

// emit_lanes' arithmetic is written out for each vector build: the vectoriser finds neither
// the signed high multiply (vpmuldq) nor, for AVX-512, the 64-bit arithmetic shift.
// The vectorised output stage of `count` <= kMax sums, each with its own parameters, in the
// words of build kBuild.
template <Build kBuild, int32_t kMax>
__attribute__((always_inline)) inline void emit_lanes_of(const int32_t* bias, const int32_t* multiplier,
                                                         const int32_t* shift, int32_t zero_point, int32_t activation_min,
                                                         const int32_t* acc, int32_t count, int8_t* dst) {
#if defined(CFN_HOST_AVX2)
  if constexpr (kBuild == Build::Avx2) {
    emit_lanes_avx2(bias, multiplier, shift, zero_point, activation_min, acc, count, dst);
  } else if constexpr (kBuild == Build::Vnni) {
    emit_lanes_vnni(bias, multiplier, shift, zero_point, activation_min, acc, count, dst);
  } else {
    emit_lanes<kMax>(bias, multiplier, shift, zero_point, activation_min, acc, count, dst);
  }
#else
  emit_lanes<kMax>(bias, multiplier, shift, zero_point, activation_min, acc, count, dst);
#endif
}

// Channels first .. first + count - 1 (count <= kEmitChunk).
template <Build kBuild>
__attribute__((always_inline)) inline void emit_run(const OutputStage& stage, bool vector_emit, const int32_t* acc,
                                                    int32_t first, int32_t count, int8_t* dst) {
  if (vector_emit) {
    emit_lanes_of<kBuild, kEmitChunk>(stage.bias + first, stage.multiplier + first, stage.shift + first,
                                      stage.zero_point, stage.activation_min, acc, count, dst);
  } else {
    for (int32_t i = 0; i < count; ++i) dst[i] = stage(acc[i], first + i);
  }
}

// A row of output pixels' sums (row_values = pixels x out_c <= kMax) at once, with each
// pixel's channel parameters repeated along the row (repeat_channels).
template <Build kBuild, int32_t kMax>
__attribute__((always_inline)) inline void emit_row(const OutputStage& stage, bool vector_emit, int32_t out_c,
                                                    const int32_t* row_bias, const int32_t* row_multiplier,
                                                    const int32_t* row_shift, const int32_t* sums, int32_t row_values,
                                                    int8_t* dst) {
  if (vector_emit) {
    emit_lanes_of<kBuild, kMax>(row_bias, row_multiplier, row_shift, stage.zero_point, stage.activation_min, sums,
                                row_values, dst);
  } else {
    for (int32_t i = 0; i < row_values; ++i) dst[i] = stage(sums[i], i % out_c);
  }
}
#endif

}  // namespace

Status check_layer(const spec::Layer& layer, const QuantizedLayer& q) {
  if (q.weights == nullptr || q.bias == nullptr || q.multiplier == nullptr || q.shift == nullptr) {
    return Status::NullPointer;
  }
  if (!dimension_ok(layer.in_h) || !dimension_ok(layer.in_w) || !dimension_ok(layer.in_c) ||
      !dimension_ok(layer.out_c) || !dimension_ok(layer.kernel) || !dimension_ok(layer.stride) ||
      layer.pad < 0 || layer.pad >= layer.kernel) {
    return Status::BadShape;
  }
  if (layer.op == spec::Op::Dense &&
      (layer.in_h != 1 || layer.in_w != 1 || layer.kernel != 1 || layer.pad != 0)) {
    return Status::BadShape;
  }
  if (layer.op == spec::Op::Conv2d && (layer.out_h() <= 0 || layer.out_w() <= 0)) {
    return Status::BadShape;
  }
  if (!zero_point_ok(q.input_zero_point) || !zero_point_ok(q.output_zero_point)) {
    return Status::BadQuantization;
  }
  // The int32 accumulator must hold every sum of products: taps * max|x + offset| * 128
  // (x in [-128, 127], offset = -input zero point; |w| <= 128 for any int8 weight). The bias
  // is added afterwards with saturation, so it cannot overflow. Too many taps: BadShape.
  const int64_t taps = int64_t{layer.kernel} * layer.kernel * layer.in_c;
  const int64_t max_input = q.input_zero_point < 0 ? int64_t{kInt8Max} - q.input_zero_point
                                                   : q.input_zero_point - int64_t{kInt8Min};
  if (taps * max_input * 128 > std::numeric_limits<int32_t>::max()) return Status::BadShape;
  for (int32_t c = 0; c < layer.out_c; ++c) {
    if (q.shift[c] < kMinShift || q.shift[c] > kMaxShift) return Status::BadQuantization;
  }
  return Status::Ok;
}

namespace {

// The inner loops. Both targets compute exactly the integer sum the reference defines,
// acc = sum (x + input_offset) * w over the taps inside the image (padded taps contribute 0);
// int32 addition is associative, so the order of the products does not change a bit.
//
// Cortex-M7 (DSP extension): no scratch. Four output channels (or dense rows) per pass: each
// word of four inputs is loaded once, split into two int16 pairs (SXTB16, SXTB16 ROR #8: lanes
// 0,2 and 1,3), offset with SADD16 and multiplied with the matching pairs of each channel's
// weight word by two SMLAD (dual 16-bit multiply-accumulate): per 16 MACs 4 + 4 * 5 = 24
// instructions plus the loop. Weights stream once, in their int8 row-major layout.
//
// Host (no DSP): the input is first widened once to int16 with the offset added (the im2col
// column of one output pixel, or the dense input), then each channel is one contiguous
// int16 x int8 -> int32 dot product, a loop shape GCC vectorises (pmaddwd on x86-64).
#if defined(__ARM_FEATURE_DSP)

inline uint32_t load_word(const int8_t* p) {
  uint32_t v;
  __builtin_memcpy(&v, p, sizeof v);  // one LDR: the M7 allows unaligned word loads
  return v;
}
inline uint32_t sxtb16(uint32_t v) {
  uint32_t r;
  __asm__("sxtb16 %0, %1" : "=r"(r) : "r"(v));
  return r;
}
inline uint32_t sxtb16_ror8(uint32_t v) {
  uint32_t r;
  __asm__("sxtb16 %0, %1, ror #8" : "=r"(r) : "r"(v));
  return r;
}
inline uint32_t sadd16(uint32_t a, uint32_t b) {
  uint32_t r;
  __asm__("sadd16 %0, %1, %2" : "=r"(r) : "r"(a), "r"(b));
  return r;
}
inline int32_t smlad(uint32_t a, uint32_t b, int32_t acc) {
  int32_t r;
  __asm__("smlad %0, %1, %2, %3" : "=r"(r) : "r"(a), "r"(b), "r"(acc));
  return r;
}

// acc[r] += sum_i (x[i] + offset) * w[r * stride + i], i < n, r < 4.
__attribute__((always_inline)) inline void dot4(const int8_t* x, const int8_t* w, int32_t stride, int32_t n,
                                                int32_t offset, int32_t* acc) {
  const uint32_t off16 = static_cast<uint32_t>(offset) & 0xFFFFU;
  const uint32_t off2 = off16 | (off16 << 16);
  const int8_t* w0 = w;
  const int8_t* w1 = w0 + stride;
  const int8_t* w2 = w1 + stride;
  const int8_t* w3 = w2 + stride;
  int32_t a0 = acc[0], a1 = acc[1], a2 = acc[2], a3 = acc[3];
  int32_t blocks = n >> 2;
  while (blocks-- > 0) {
    const uint32_t xv = load_word(x);
    x += 4;
    const uint32_t xe = sadd16(sxtb16(xv), off2);       // x0 + o, x2 + o
    const uint32_t xo = sadd16(sxtb16_ror8(xv), off2);  // x1 + o, x3 + o
    uint32_t wv = load_word(w0);
    w0 += 4;
    a0 = smlad(sxtb16(wv), xe, a0);
    a0 = smlad(sxtb16_ror8(wv), xo, a0);
    wv = load_word(w1);
    w1 += 4;
    a1 = smlad(sxtb16(wv), xe, a1);
    a1 = smlad(sxtb16_ror8(wv), xo, a1);
    wv = load_word(w2);
    w2 += 4;
    a2 = smlad(sxtb16(wv), xe, a2);
    a2 = smlad(sxtb16_ror8(wv), xo, a2);
    wv = load_word(w3);
    w3 += 4;
    a3 = smlad(sxtb16(wv), xe, a3);
    a3 = smlad(sxtb16_ror8(wv), xo, a3);
  }
  for (int32_t i = 0; i < (n & 3); ++i) {
    const int32_t xi = int32_t{x[i]} + offset;
    a0 += xi * int32_t{w0[i]};
    a1 += xi * int32_t{w1[i]};
    a2 += xi * int32_t{w2[i]};
    a3 += xi * int32_t{w3[i]};
  }
  acc[0] = a0;
  acc[1] = a1;
  acc[2] = a2;
  acc[3] = a3;
}

__attribute__((always_inline)) inline int32_t dot1(const int8_t* x, const int8_t* w, int32_t n, int32_t offset,
                                                   int32_t acc) {
  const uint32_t off16 = static_cast<uint32_t>(offset) & 0xFFFFU;
  const uint32_t off2 = off16 | (off16 << 16);
  int32_t blocks = n >> 2;
  while (blocks-- > 0) {
    const uint32_t xv = load_word(x);
    const uint32_t wv = load_word(w);
    x += 4;
    w += 4;
    acc = smlad(sxtb16(wv), sadd16(sxtb16(xv), off2), acc);
    acc = smlad(sxtb16_ror8(wv), sadd16(sxtb16_ror8(xv), off2), acc);
  }
  for (int32_t i = 0; i < (n & 3); ++i) acc += (int32_t{x[i]} + offset) * int32_t{w[i]};
  return acc;
}

// Widened inputs: groups of four values stored as int16 in the order x0 x2 x1 x3 (the lanes
// SXTB16 and SXTB16 ROR #8 give a weight word), so the inner loop reads two ready pairs per
// group; the n % 4 tail is stored in natural order.
constexpr int32_t kMaxWidened = 4096;

void widen_reordered(const int8_t* x, int32_t n, int32_t offset, int16_t* out) {
  const uint32_t off16 = static_cast<uint32_t>(offset) & 0xFFFFU;
  const uint32_t off2 = off16 | (off16 << 16);
  int32_t blocks = n >> 2;
  uint32_t* dst = reinterpret_cast<uint32_t*>(__builtin_assume_aligned(out, 4));
  while (blocks-- > 0) {
    const uint32_t xv = load_word(x);
    x += 4;
    dst[0] = sadd16(sxtb16(xv), off2);
    dst[1] = sadd16(sxtb16_ror8(xv), off2);
    dst += 2;
  }
  int16_t* tail = reinterpret_cast<int16_t*>(dst);
  for (int32_t i = 0; i < (n & 3); ++i) tail[i] = static_cast<int16_t>(int32_t{x[i]} + offset);
}

// acc[r] = sum_i xw[i] * w[r * stride + i], i < n, r < 2: eight inputs per pass (two LDRD of
// ready pairs), two weight words per row; fits the registers without spilling.
__attribute__((always_inline)) inline void dot2_widened(const int16_t* xw, const int8_t* w, int32_t stride,
                                                        int32_t n, int32_t* acc) {
  const uint32_t* x = reinterpret_cast<const uint32_t*>(__builtin_assume_aligned(xw, 8));
  const int8_t* w0 = w;
  const int8_t* w1 = w0 + stride;
  int32_t a0 = 0, a1 = 0;
  if ((n >> 3) > 0) {
    // Hand-scheduled: 2 LDRD + per row 2 x (LDR, SXTB16, SMLAD, SXTB16 ROR, SMLAD) + loop = 24
    // instructions per 16 MACs in 12 registers (the compiler's version spilled).
    const uint32_t* end = x + 4 * (n >> 3);
    uint32_t xe0, xo0, xe1, xo1, t, u;
    __asm__ volatile(
        "1:\n\t"
        "ldrd %[xe0], %[xo0], [%[x]], #8\n\t"
        "ldrd %[xe1], %[xo1], [%[x]], #8\n\t"
        "ldr %[t], [%[w0]], #4\n\t"
        "sxtb16 %[u], %[t]\n\t"
        "smlad %[a0], %[u], %[xe0], %[a0]\n\t"
        "sxtb16 %[t], %[t], ror #8\n\t"
        "smlad %[a0], %[t], %[xo0], %[a0]\n\t"
        "ldr %[t], [%[w0]], #4\n\t"
        "sxtb16 %[u], %[t]\n\t"
        "smlad %[a0], %[u], %[xe1], %[a0]\n\t"
        "sxtb16 %[t], %[t], ror #8\n\t"
        "smlad %[a0], %[t], %[xo1], %[a0]\n\t"
        "ldr %[t], [%[w1]], #4\n\t"
        "sxtb16 %[u], %[t]\n\t"
        "smlad %[a1], %[u], %[xe0], %[a1]\n\t"
        "sxtb16 %[t], %[t], ror #8\n\t"
        "smlad %[a1], %[t], %[xo0], %[a1]\n\t"
        "ldr %[t], [%[w1]], #4\n\t"
        "sxtb16 %[u], %[t]\n\t"
        "smlad %[a1], %[u], %[xe1], %[a1]\n\t"
        "sxtb16 %[t], %[t], ror #8\n\t"
        "smlad %[a1], %[t], %[xo1], %[a1]\n\t"
        "cmp %[x], %[end]\n\t"
        "bne 1b"
        : [x] "+r"(x), [w0] "+r"(w0), [w1] "+r"(w1), [a0] "+r"(a0), [a1] "+r"(a1), [xe0] "=&r"(xe0),
          [xo0] "=&r"(xo0), [xe1] "=&r"(xe1), [xo1] "=&r"(xo1), [t] "=&r"(t), [u] "=&r"(u)
        : [end] "r"(end)
        : "cc", "memory");
  }
  if ((n & 4) != 0) {
    const uint32_t xe = x[0], xo = x[1];
    x += 2;
    uint32_t wv = load_word(w0);
    w0 += 4;
    a0 = smlad(sxtb16(wv), xe, a0);
    a0 = smlad(sxtb16_ror8(wv), xo, a0);
    wv = load_word(w1);
    w1 += 4;
    a1 = smlad(sxtb16(wv), xe, a1);
    a1 = smlad(sxtb16_ror8(wv), xo, a1);
  }
  const int16_t* tail = reinterpret_cast<const int16_t*>(x);
  for (int32_t i = 0; i < (n & 3); ++i) {
    const int32_t xi = tail[i];
    a0 += xi * int32_t{w0[i]};
    a1 += xi * int32_t{w1[i]};
  }
  acc[0] = a0;
  acc[1] = a1;
}

__attribute__((always_inline)) inline int32_t dot1_widened(const int16_t* xw, const int8_t* w, int32_t n) {
  const uint32_t* x = reinterpret_cast<const uint32_t*>(__builtin_assume_aligned(xw, 4));
  int32_t acc = 0;
  int32_t blocks = n >> 2;
  while (blocks-- > 0) {
    const uint32_t wv = load_word(w);
    w += 4;
    acc = smlad(sxtb16(wv), x[0], acc);
    acc = smlad(sxtb16_ror8(wv), x[1], acc);
    x += 2;
  }
  const int16_t* tail = reinterpret_cast<const int16_t*>(x);
  for (int32_t i = 0; i < (n & 3); ++i) acc += int32_t{tail[i]} * int32_t{w[i]};
  return acc;
}

#else  // host: widen once, then vectorisable int16 x int8 dot products

// Longest im2col column / dense input widened on the stack; longer ones take the direct loop.
constexpr int32_t kMaxWidened = 4096;
constexpr int32_t kWidenBlock = 16;  // int16 lanes of one vectorised step (two 128-bit pmaddwd)

__attribute__((always_inline)) inline int32_t dot_widened(const int16_t* x, const int8_t* w, int32_t n) {
  int32_t acc = 0;
  for (int32_t i = 0; i < n; ++i) acc += int32_t{x[i]} * int32_t{w[i]};
  return acc;
}

// Four filters at a stride against one column: the column is loaded once for all four.
__attribute__((always_inline)) inline void dot_widened4(const int16_t* x, const int8_t* w, int32_t stride, int32_t n, int32_t* acc) {
  const int8_t* w0 = w;
  const int8_t* w1 = w0 + stride;
  const int8_t* w2 = w1 + stride;
  const int8_t* w3 = w2 + stride;
  int32_t a0 = 0, a1 = 0, a2 = 0, a3 = 0;
  for (int32_t i = 0; i < n; ++i) {
    const int32_t xi = x[i];
    a0 += xi * int32_t{w0[i]};
    a1 += xi * int32_t{w1[i]};
    a2 += xi * int32_t{w2[i]};
    a3 += xi * int32_t{w3[i]};
  }
  acc[0] = a0;
  acc[1] = a1;
  acc[2] = a2;
  acc[3] = a3;
}

// Widened weights: on the host a conv layer's filters are widened once per call to int16, each
// zero-padded to a whole number of vector blocks, and reused by every output pixel; the inner
// loop is then int16 x int16 (one pmaddwd per 8 MACs) with no sign extension of a weight per
// use, which was most of its time. Layers with more weights take the int8 path above.
constexpr int32_t kMaxWidenedWeights = 16384;  // int16 entries: 32 KiB of stack

// Two output pixels (columns x0, x1) against four widened filters: every weight load serves
// two pixels and every column load four filters. acc = {p0 f0..f3, p1 f0..f3}.
__attribute__((always_inline)) inline void dot_widened_2x4(const int16_t* x0, const int16_t* x1, const int16_t* w, int32_t stride, int32_t n,
                     int32_t* acc) {
  const int16_t* w0 = w;
  const int16_t* w1 = w0 + stride;
  const int16_t* w2 = w1 + stride;
  const int16_t* w3 = w2 + stride;
  int32_t a0 = 0, a1 = 0, a2 = 0, a3 = 0, b0 = 0, b1 = 0, b2 = 0, b3 = 0;
  for (int32_t i = 0; i < n; ++i) {
    const int32_t xa = x0[i];
    const int32_t xb = x1[i];
    a0 += xa * int32_t{w0[i]};
    a1 += xa * int32_t{w1[i]};
    a2 += xa * int32_t{w2[i]};
    a3 += xa * int32_t{w3[i]};
    b0 += xb * int32_t{w0[i]};
    b1 += xb * int32_t{w1[i]};
    b2 += xb * int32_t{w2[i]};
    b3 += xb * int32_t{w3[i]};
  }
  acc[0] = a0;
  acc[1] = a1;
  acc[2] = a2;
  acc[3] = a3;
  acc[4] = b0;
  acc[5] = b1;
  acc[6] = b2;
  acc[7] = b3;
}

__attribute__((always_inline)) inline int32_t dot_widened_both(const int16_t* x, const int16_t* w, int32_t n) {
  int32_t acc = 0;
  for (int32_t i = 0; i < n; ++i) acc += int32_t{x[i]} * int32_t{w[i]};
  return acc;
}

__attribute__((always_inline)) inline int32_t dot_direct(const int8_t* x, const int8_t* w, int32_t n, int32_t offset) {
  int32_t acc = 0;
  for (int32_t i = 0; i < n; ++i) acc += (int32_t{x[i]} + offset) * int32_t{w[i]};
  return acc;
}

#endif

#if !defined(__ARM_FEATURE_DSP)
// im2col of output pixel (oy, ox): the whole window as x + offset, 0 for padded taps, in OHWI
// order (filter_size values). T: int16_t (the widened loops) or uint8_t (the VNNI loops, whose
// inputs lie at or above their zero point, so x + offset is in [0, 255]).
template <class T>
__attribute__((always_inline)) inline void im2col(const spec::Layer& layer, const int8_t* in, int32_t oy, int32_t ox,
                                                  int32_t input_offset, T* column) {
  const int32_t k = layer.kernel;
  const int32_t in_c = layer.in_c;
  const int32_t y0 = oy * layer.stride - layer.pad;
  const int32_t x0 = ox * layer.stride - layer.pad;
  const int32_t ky_begin = y0 < 0 ? -y0 : 0;
  const int32_t ky_end = (y0 + k > layer.in_h) ? layer.in_h - y0 : k;
  const int32_t kx_begin = x0 < 0 ? -x0 : 0;
  const int32_t kx_end = (x0 + k > layer.in_w) ? layer.in_w - x0 : k;
  const int32_t seg_begin = kx_begin * in_c;
  const int32_t seg_len = (kx_end - kx_begin) * in_c;
  const int32_t row_len = k * in_c;
  for (int32_t ky = 0; ky < k; ++ky) {
    T* col = column + ky * row_len;
    if (ky < ky_begin || ky >= ky_end) {
      for (int32_t i = 0; i < row_len; ++i) col[i] = 0;
      continue;
    }
    const int8_t* src = in + ((y0 + ky) * layer.in_w + x0) * in_c + seg_begin;
    for (int32_t i = 0; i < seg_begin; ++i) col[i] = 0;
    for (int32_t i = 0; i < seg_len; ++i) col[seg_begin + i] = static_cast<T>(int32_t{src[i]} + input_offset);
    for (int32_t i = seg_begin + seg_len; i < row_len; ++i) col[i] = 0;
  }
}

// The input plus its offset into a zero-padded image: `pad` rows and columns of zeros around
// it (a padded tap adds nothing), and `slack` zeros after it. T as for im2col.
template <class T>
__attribute__((always_inline)) inline void pad_input(const spec::Layer& layer, const int8_t* in, int32_t input_offset,
                                                     int32_t slack, T* padded) {
  const int32_t padded_row = (layer.in_w + 2 * layer.pad) * layer.in_c;
  const int32_t row_len = layer.in_w * layer.in_c;
  for (int32_t i = 0; i < (layer.in_h + 2 * layer.pad) * padded_row + slack; ++i) padded[i] = 0;
  for (int32_t y = 0; y < layer.in_h; ++y) {
    const int8_t* src = in + static_cast<std::size_t>(y) * static_cast<std::size_t>(row_len);
    T* dst = padded + (y + layer.pad) * padded_row + layer.pad * layer.in_c;
    for (int32_t i = 0; i < row_len; ++i) dst[i] = static_cast<T>(int32_t{src[i]} + input_offset);
  }
}

// The whole conv layer with widened weights (the caller checked filter_size <= kMaxWidened
// and out_c * padded_size <= kMaxWidenedWeights): output pixels in pairs, filters in fours.
template <Build kBuild>
__attribute__((always_inline)) inline void conv2d_widened_weights_body(const spec::Layer& layer, const QuantizedLayer& q,
                                                                        const OutputStage& emit, const int8_t* in,
                                                                        int8_t* out, int32_t padded_size) {
  const int32_t filter_size = layer.kernel * layer.kernel * layer.in_c;
  const int32_t out_c = layer.out_c;
  const int32_t input_offset = -q.input_zero_point;
  const bool vector_emit = channels_vectorisable(q, out_c);
  int16_t weights[kMaxWidenedWeights];
  for (int32_t oc = 0; oc < out_c; ++oc) {
    const int8_t* src = q.weights + static_cast<std::size_t>(oc) * static_cast<std::size_t>(filter_size);
    int16_t* row = weights + oc * padded_size;
    for (int32_t i = 0; i < filter_size; ++i) row[i] = src[i];
    for (int32_t i = filter_size; i < padded_size; ++i) row[i] = 0;
  }
  // Two columns, 0 beyond filter_size (im2col writes only the first filter_size values).
  int16_t columns[2][kMaxWidened + kWidenBlock];
  for (int32_t c = 0; c < 2; ++c) {
    for (int32_t i = filter_size; i < padded_size; ++i) columns[c][i] = 0;
  }
  const int32_t out_w = layer.out_w();
  const int32_t pixels = layer.out_h() * out_w;
  for (int32_t p = 0; p < pixels; p += 2) {
    const bool pair = p + 1 < pixels;
    im2col(layer, in, p / out_w, p % out_w, input_offset, columns[0]);
    // The last pixel of an odd count pairs with itself: its second result is dropped.
    if (pair) im2col(layer, in, (p + 1) / out_w, (p + 1) % out_w, input_offset, columns[1]);
    const int16_t* second = pair ? columns[1] : columns[0];
    int8_t* dst0 = out + static_cast<std::size_t>(p) * static_cast<std::size_t>(out_c);
    int8_t* dst1 = dst0 + out_c;
    // Channels in chunks: the sums of a chunk first, then its output stage in one pass.
    for (int32_t first = 0; first < out_c; first += kEmitChunk) {
      const int32_t count = out_c - first < kEmitChunk ? out_c - first : kEmitChunk;
      int32_t acc0[kEmitChunk], acc1[kEmitChunk];
      int32_t i = 0;
      for (; i + 4 <= count; i += 4) {
        int32_t acc[8];
        dot_widened_2x4(columns[0], second, weights + (first + i) * padded_size, padded_size, padded_size, acc);
        for (int32_t r = 0; r < 4; ++r) {
          acc0[i + r] = acc[r];
          acc1[i + r] = acc[4 + r];
        }
      }
      for (; i < count; ++i) {
        const int16_t* row = weights + (first + i) * padded_size;
        acc0[i] = dot_widened_both(columns[0], row, padded_size);
        acc1[i] = dot_widened_both(second, row, padded_size);
      }
      emit_run<kBuild>(emit, vector_emit, acc0, first, count, dst0 + first);
      if (pair) emit_run<kBuild>(emit, vector_emit, acc1, first, count, dst1 + first);
    }
  }
}
#endif

#if !defined(__ARM_FEATURE_DSP)
// Small filters (the first layer: 5 x 5 taps of one channel). Against a filter of a few dozen
// taps, the widened-weights loop spends more on the horizontal sums of its dot products than on
// the products. Here the vector lanes are the output channels instead: the weights transposed
// to [tap][channel], the input widened once with its offset into a zero-padded image, and each
// output pixel summed tap by tap over all its channels at once (no horizontal sums). The
// sums are the same exact integers.
constexpr int32_t kSmallFilterTaps = 64;         // filter_size at most
constexpr int32_t kSmallFilterChannels = 32;     // out_c at most
constexpr int32_t kSmallFilterPaddedInput = 8192;  // (in_h + 2 pad) (in_w + 2 pad) in_c at most: 16 KiB
constexpr int32_t kSmallFilterRow = 1024;          // out_w out_c at most: one output row's sums

bool small_filter_fits(const spec::Layer& layer) {
  const int64_t padded_input = int64_t{layer.in_h + 2 * layer.pad} * (layer.in_w + 2 * layer.pad) * layer.in_c;
  // Every window inside the padded image: true unless the kernel is larger than the padded
  // input, where the output's one pixel has a window reaching past it.
  const bool windows_inside = layer.in_h + 2 * layer.pad >= layer.kernel && layer.in_w + 2 * layer.pad >= layer.kernel;
  return windows_inside && layer.kernel * layer.kernel * layer.in_c <= kSmallFilterTaps &&
         layer.out_c <= kSmallFilterChannels && padded_input <= kSmallFilterPaddedInput &&
         int64_t{layer.out_w()} * layer.out_c <= kSmallFilterRow;
}

// The output stage's parameters of a row of pixels (row_values = pixels x out_c), each
// pixel's channels in turn, for one vectorised pass over the row's sums.
void repeat_channels(const OutputStage& emit, int32_t out_c, int32_t row_values, int32_t* bias, int32_t* multiplier,
                     int32_t* shift) {
  for (int32_t i = 0; i < row_values; i += out_c) {
    for (int32_t oc = 0; oc < out_c; ++oc) {
      bias[i + oc] = emit.bias[oc];
      multiplier[i + oc] = emit.multiplier[oc];
      shift[i + oc] = emit.shift[oc];
    }
  }
}

// Eight int32 lanes: GCC's and Clang's vector extension, portable C++ with vector arithmetic
// (one register of the AVX2 build, the only one that takes this loop: conv2d_small_filter).
typedef int32_t Int32x8 __attribute__((vector_size(32)));

// kVectors: out_c in vectors of eight channels (a constant, so the sums stay in registers).
template <int32_t kVectors>
__attribute__((always_inline)) inline void conv2d_small_filter_lanes(const spec::Layer& layer, const QuantizedLayer& q,
                                                                      const OutputStage& emit, const int8_t* in, int8_t* out) {
  const int32_t k = layer.kernel;
  const int32_t in_c = layer.in_c;
  const int32_t out_c = layer.out_c;
  const int32_t filter_size = k * k * in_c;
  const bool vector_emit = channels_vectorisable(q, out_c);
  Int32x8 weights[kSmallFilterTaps][static_cast<std::size_t>(kVectors)];  // [tap][channel / 8], 0 past out_c
  for (int32_t tap = 0; tap < filter_size; ++tap) {
    for (int32_t v = 0; v < kVectors; ++v) {
      for (int32_t lane = 0; lane < 8; ++lane) {
        const int32_t oc = 8 * v + lane;
        weights[tap][v][lane] = oc < out_c ? int32_t{q.weights[static_cast<std::size_t>(oc) * static_cast<std::size_t>(filter_size) +
                                                             static_cast<std::size_t>(tap)]}
                                           : 0;
      }
    }
  }
  // The input plus its offset, zero-padded (a padded tap adds nothing, as the other loops skip it).
  const int32_t padded_w = layer.in_w + 2 * layer.pad;
  int16_t padded[kSmallFilterPaddedInput];
  pad_input(layer, in, -q.input_zero_point, 0, padded);
  const int32_t out_w = layer.out_w();
  const int32_t out_h = layer.out_h();
  const int32_t row_len = k * in_c;
  const int32_t row_values = out_w * out_c;
  // A row of output pixels goes through the output stage at once, its channels' parameters
  // repeated for each pixel (the same arithmetic per value, in one long vectorised loop).
  int32_t row_bias[kSmallFilterRow], row_multiplier[kSmallFilterRow], row_shift[kSmallFilterRow];
  int32_t row_sums[kSmallFilterRow];
  if (vector_emit) repeat_channels(emit, out_c, row_values, row_bias, row_multiplier, row_shift);
  int8_t* dst = out;
  for (int32_t oy = 0; oy < out_h; ++oy) {
    for (int32_t ox = 0; ox < out_w; ++ox) {
      Int32x8 acc[static_cast<std::size_t>(kVectors)] = {};
      const int16_t* window = padded + (oy * layer.stride * padded_w + ox * layer.stride) * in_c;
      for (int32_t ky = 0; ky < k; ++ky) {
        const int16_t* row = window + ky * padded_w * in_c;
        const Int32x8(*w)[static_cast<std::size_t>(kVectors)] = weights + ky * row_len;
        for (int32_t i = 0; i < row_len; ++i) {
          const Int32x8 x = Int32x8{} + int32_t{row[i]};  // broadcast
          for (int32_t v = 0; v < kVectors; ++v) acc[v] += x * w[i][v];
        }
      }
      int32_t sums[static_cast<std::size_t>(8 * kVectors)];
      __builtin_memcpy(sums, acc, sizeof sums);
      for (int32_t oc = 0; oc < out_c; ++oc) row_sums[ox * out_c + oc] = sums[oc];
    }
    emit_row<Build::Avx2, kSmallFilterRow>(emit, vector_emit, out_c, row_bias, row_multiplier, row_shift, row_sums,
                                           row_values, dst);
    dst += row_values;
  }
}

__attribute__((always_inline)) inline void conv2d_small_filter_body(const spec::Layer& layer, const QuantizedLayer& q,
                                                                     const OutputStage& emit, const int8_t* in, int8_t* out) {
  if (layer.out_c <= 8) return conv2d_small_filter_lanes<1>(layer, q, emit, in, out);
  if (layer.out_c <= 16) return conv2d_small_filter_lanes<2>(layer, q, emit, in, out);
  if (layer.out_c <= 24) return conv2d_small_filter_lanes<3>(layer, q, emit, in, out);
  conv2d_small_filter_lanes<4>(layer, q, emit, in, out);
}

// The host's dense layer: the input widened once, then rows in fours against it.
template <Build kBuild>
__attribute__((always_inline)) inline void dense_host_body(const spec::Layer& layer, const QuantizedLayer& q,
                                                          const OutputStage& emit, const int8_t* in, int8_t* out) {
  const int32_t n = layer.in_c;
  const int32_t input_offset = -q.input_zero_point;
  const bool vector_emit = channels_vectorisable(q, layer.out_c);
  const bool widen = n <= kMaxWidened;
  int16_t widened[kMaxWidened + kWidenBlock];
  const int32_t padded_n = (n + kWidenBlock - 1) / kWidenBlock * kWidenBlock;
  if (widen) {
    for (int32_t i = 0; i < n; ++i) widened[i] = static_cast<int16_t>(int32_t{in[i]} + input_offset);
    for (int32_t i = n; i < padded_n; ++i) widened[i] = 0;
  }
  // A row's dot product runs on to the padded length only while the bytes it reads past the
  // row lie inside the weights array.
  const int64_t weights_end = int64_t{layer.out_c} * n;
  // Rows in chunks: the sums of a chunk first, then its output stage in one pass.
  for (int32_t first = 0; first < layer.out_c; first += kEmitChunk) {
    const int32_t count = layer.out_c - first < kEmitChunk ? layer.out_c - first : kEmitChunk;
    int32_t acc[kEmitChunk];
    int32_t i = 0;
    if (widen) {
      for (; i + 4 <= count; i += 4) {
        const int32_t row = first + i;
        const bool pad_ok = int64_t{row + 3} * n + padded_n <= weights_end;
        dot_widened4(widened, q.weights + static_cast<std::size_t>(row) * static_cast<std::size_t>(n), n,
                     pad_ok ? padded_n : n, acc + i);
      }
    }
    for (; i < count; ++i) {
      const int8_t* w = q.weights + static_cast<std::size_t>(first + i) * static_cast<std::size_t>(n);
      acc[i] = widen ? dot_widened(widened, w, n) : dot_direct(in, w, n, input_offset);
    }
    emit_run<kBuild>(emit, vector_emit, acc, first, count, out + first);
  }
}

#if defined(CFN_HOST_AVX2)
// The VNNI build (see use_vnni). A layer takes it when every input value x is at or above the
// input zero point, so that x + input_offset is a byte in [0, 255]: vpdpbusd's unsigned
// operand. The weights are its signed operand as they are stored. One instruction sums four
// products into each int32 lane, without saturation; check_layer's bound keeps every sum
// inside int32, so the sums are the exact integers of the other builds.

bool inputs_at_or_above(const int8_t* in, int32_t n, int32_t zero_point) {
  int32_t low = kInt8Max;
  for (int32_t i = 0; i < n; ++i) low = in[i] < low ? in[i] : low;
  return low >= zero_point;
}

// Convolutions, any kernel: the vector lanes are the output channels (eight per 256-bit vector,
// as in the small-filter loop), and each vpdpbusd takes four consecutive taps of one kernel row:
// the four input bytes broadcast to every lane against each channel's four weights. A kernel
// row of k in_c taps is ceil(k in_c / 4) groups; the weights past the row's end are 0, so the
// bytes a last group reads beyond its window (the next pixel's, or the padding) add nothing.
// Four output pixels at a time keep four times as many sums in flight as one would.
constexpr int32_t kVnniChannels = 32;          // out_c at most: four vectors
constexpr int32_t kVnniGroups = 256;           // kernel rows x groups per row, at most
constexpr int32_t kVnniPaddedInput = 32768;    // bytes of the padded input, with its slack
constexpr int32_t kVnniRow = kSmallFilterRow;  // out_w out_c at most: one output row's sums
constexpr int32_t kVnniPixels = 4;             // output pixels summed together
constexpr int32_t kVnniLanesMinPixels = 32;    // fewer output pixels take conv2d_vnni_columns

bool conv_vnni_fits(const spec::Layer& layer) {
  const int64_t padded_input = int64_t{layer.in_h + 2 * layer.pad} * (layer.in_w + 2 * layer.pad) * layer.in_c;
  const bool windows_inside = layer.in_h + 2 * layer.pad >= layer.kernel && layer.in_w + 2 * layer.pad >= layer.kernel;
  const int64_t groups = int64_t{layer.kernel} * ((int64_t{layer.kernel} * layer.in_c + 3) / 4);
  return windows_inside && layer.out_c <= kVnniChannels && groups <= kVnniGroups && padded_input + 4 <= kVnniPaddedInput &&
         int64_t{layer.out_w()} * layer.out_c <= kVnniRow;
}

template <int32_t kVectors>
CFN_VNNI_TARGET void conv2d_vnni_lanes(const spec::Layer& layer, const QuantizedLayer& q, const OutputStage& emit,
                                       const int8_t* in, int8_t* out) {
  const int32_t k = layer.kernel;
  const int32_t in_c = layer.in_c;
  const int32_t out_c = layer.out_c;
  const int32_t filter_size = k * k * in_c;
  const int32_t row_len = k * in_c;
  const int32_t groups = (row_len + 3) / 4;
  const bool vector_emit = channels_vectorisable(q, out_c);
  // [ky][group][vector]: lane l of vector v holds channel 8 v + l's taps 4 g .. 4 g + 3 of
  // kernel row ky (0 past the row and past out_c).
  alignas(32) int8_t weights[static_cast<std::size_t>(kVnniGroups * kVectors * 32)];
  for (int32_t ky = 0; ky < k; ++ky) {
    for (int32_t g = 0; g < groups; ++g) {
      int8_t* dst = weights + ((ky * groups + g) * kVectors) * 32;
      for (int32_t oc = 0; oc < 8 * kVectors; ++oc) {
        for (int32_t j = 0; j < 4; ++j) {
          const int32_t tap = 4 * g + j;
          dst[4 * oc + j] = oc < out_c && tap < row_len
                                ? q.weights[static_cast<std::size_t>(oc) * static_cast<std::size_t>(filter_size) +
                                            static_cast<std::size_t>(ky * row_len + tap)]
                                : int8_t{0};
        }
      }
    }
  }
  // The input as offset bytes, zero-padded, with four bytes of slack after it for the last
  // group's reads.
  const int32_t padded_row = (layer.in_w + 2 * layer.pad) * in_c;
  alignas(32) uint8_t padded[kVnniPaddedInput];
  pad_input(layer, in, -q.input_zero_point, 4, padded);
  const int32_t out_w = layer.out_w();
  const int32_t out_h = layer.out_h();
  const int32_t row_values = out_w * out_c;
  int32_t row_bias[kVnniRow], row_multiplier[kVnniRow], row_shift[kVnniRow];
  // A pixel's last vector runs past its out_c channels into the next pixel's (stored after
  // it, in order) or into the slack after the row.
  int32_t row_sums[kVnniRow + 8 * kVnniChannels];
  if (vector_emit) repeat_channels(emit, out_c, row_values, row_bias, row_multiplier, row_shift);
  int8_t* dst = out;
  for (int32_t oy = 0; oy < out_h; ++oy) {
    const uint8_t* band = padded + oy * layer.stride * padded_row;
    for (int32_t ox = 0; ox < out_w; ox += kVnniPixels) {
      // Past the row's end the last pixel is summed again, and not stored.
      const uint8_t* window[kVnniPixels];
      for (int32_t p = 0; p < kVnniPixels; ++p) {
        const int32_t x = ox + p < out_w ? ox + p : out_w - 1;
        window[p] = band + x * layer.stride * in_c;
      }
      __m256i acc[kVnniPixels][static_cast<std::size_t>(kVectors)];
      for (int32_t p = 0; p < kVnniPixels; ++p) {
        for (int32_t v = 0; v < kVectors; ++v) acc[p][v] = _mm256_setzero_si256();
      }
      for (int32_t ky = 0; ky < k; ++ky) {
        const int8_t* w = weights + ky * groups * kVectors * 32;
        const int32_t row = ky * padded_row;
        for (int32_t g = 0; g < groups; ++g, w += kVectors * 32) {
          __m256i wv[static_cast<std::size_t>(kVectors)];
          for (int32_t v = 0; v < kVectors; ++v) wv[v] = _mm256_load_si256(reinterpret_cast<const __m256i*>(w + 32 * v));
          for (int32_t p = 0; p < kVnniPixels; ++p) {
            int32_t four;
            __builtin_memcpy(&four, window[p] + row + 4 * g, 4);
            const __m256i x = _mm256_set1_epi32(four);
            for (int32_t v = 0; v < kVectors; ++v) acc[p][v] = _mm256_dpbusd_epi32(acc[p][v], x, wv[v]);
          }
        }
      }
      const int32_t count = out_w - ox < kVnniPixels ? out_w - ox : kVnniPixels;
      for (int32_t p = 0; p < count; ++p) {
        int32_t* sums = row_sums + (ox + p) * out_c;
        for (int32_t v = 0; v < kVectors; ++v) _mm256_storeu_si256(reinterpret_cast<__m256i*>(sums + 8 * v), acc[p][v]);
      }
    }
    emit_row<Build::Vnni, kVnniRow>(emit, vector_emit, out_c, row_bias, row_multiplier, row_shift, row_sums, row_values,
                                     dst);
    dst += row_values;
  }
}

void conv2d_vnni(const spec::Layer& layer, const QuantizedLayer& q, const OutputStage& emit, const int8_t* in,
                 int8_t* out) {
  if (layer.out_c <= 8) return conv2d_vnni_lanes<1>(layer, q, emit, in, out);
  if (layer.out_c <= 16) return conv2d_vnni_lanes<2>(layer, q, emit, in, out);
  if (layer.out_c <= 24) return conv2d_vnni_lanes<3>(layer, q, emit, in, out);
  conv2d_vnni_lanes<4>(layer, q, emit, in, out);
}

// The four sums of four vectors' lanes: a transposing tree of 32-bit and 64-bit interleaves,
// then the four 128-bit quarters added.
CFN_VNNI_TARGET inline void sum_lanes4(__m512i a0, __m512i a1, __m512i a2, __m512i a3, int32_t* sums) {
  const __m512i t0 = _mm512_add_epi32(_mm512_unpacklo_epi32(a0, a1), _mm512_unpackhi_epi32(a0, a1));
  const __m512i t1 = _mm512_add_epi32(_mm512_unpacklo_epi32(a2, a3), _mm512_unpackhi_epi32(a2, a3));
  __m512i u = _mm512_add_epi32(_mm512_unpacklo_epi64(t0, t1), _mm512_unpackhi_epi64(t0, t1));  // quarters: a0 a1 a2 a3
  u = _mm512_add_epi32(u, _mm512_shuffle_i64x2(u, u, 0x4E));
  u = _mm512_add_epi32(u, _mm512_shuffle_i64x2(u, u, 0xB1));
  _mm_storeu_si128(reinterpret_cast<__m128i*>(sums), _mm512_castsi512_si128(u));
}

// A prefetch of the bytes `ahead` past p (the next four rows' block): in a flight the camera
// and the physics leave the 1.7 MB of dense weights out of the caches between two frames.
// The address is formed as an integer, as it may lie past the weights' end (a prefetch never
// faults, and no byte is read from it).
CFN_VNNI_TARGET inline void prefetch_ahead(const int8_t* p, std::size_t ahead) {
  _mm_prefetch(reinterpret_cast<const char*>(reinterpret_cast<std::uintptr_t>(p) + ahead), _MM_HINT_T0);
}

// `rows` dot products of the offset bytes x (n of them, then zeros to the next multiple of
// 64) with the rows of w (n weights each, one after the other): four rows at a time, 64 bytes
// a vpdpbusd. A row's last partial block is a masked load, so nothing past a row is read.
CFN_VNNI_TARGET inline void dot_rows_vnni(const uint8_t* x, const int8_t* w, int32_t n, int32_t rows, int32_t* acc) {
  const int32_t blocks = n / 64;
  const int32_t tail = n % 64;
  const __mmask64 tail_mask = tail == 0 ? __mmask64{0} : (~__mmask64{0} >> (64 - tail));
  const std::size_t stride = static_cast<std::size_t>(n);
  int32_t r = 0;
  for (; r < rows; r += 4) {
    // The last group of a count not divisible by four repeats its last row.
    const int8_t* w0 = w + static_cast<std::size_t>(r) * stride;
    const int8_t* w1 = r + 1 < rows ? w0 + stride : w0;
    const int8_t* w2 = r + 2 < rows ? w0 + 2 * stride : w0;
    const int8_t* w3 = r + 3 < rows ? w0 + 3 * stride : w0;
    __m512i a0 = _mm512_setzero_si512(), a1 = _mm512_setzero_si512(), a2 = _mm512_setzero_si512(),
            a3 = _mm512_setzero_si512();
    for (int32_t b = 0; b < blocks; ++b) {
      const __m512i xb = _mm512_load_si512(x + 64 * b);
      prefetch_ahead(w0, 4 * stride + 64 * static_cast<std::size_t>(b));
      prefetch_ahead(w1, 4 * stride + 64 * static_cast<std::size_t>(b));
      prefetch_ahead(w2, 4 * stride + 64 * static_cast<std::size_t>(b));
      prefetch_ahead(w3, 4 * stride + 64 * static_cast<std::size_t>(b));
      a0 = _mm512_dpbusd_epi32(a0, xb, _mm512_loadu_si512(w0 + 64 * b));
      a1 = _mm512_dpbusd_epi32(a1, xb, _mm512_loadu_si512(w1 + 64 * b));
      a2 = _mm512_dpbusd_epi32(a2, xb, _mm512_loadu_si512(w2 + 64 * b));
      a3 = _mm512_dpbusd_epi32(a3, xb, _mm512_loadu_si512(w3 + 64 * b));
    }
    if (tail != 0) {
      const __m512i xb = _mm512_load_si512(x + 64 * blocks);
      a0 = _mm512_dpbusd_epi32(a0, xb, _mm512_maskz_loadu_epi8(tail_mask, w0 + 64 * blocks));
      a1 = _mm512_dpbusd_epi32(a1, xb, _mm512_maskz_loadu_epi8(tail_mask, w1 + 64 * blocks));
      a2 = _mm512_dpbusd_epi32(a2, xb, _mm512_maskz_loadu_epi8(tail_mask, w2 + 64 * blocks));
      a3 = _mm512_dpbusd_epi32(a3, xb, _mm512_maskz_loadu_epi8(tail_mask, w3 + 64 * blocks));
    }
    int32_t sums[4];
    sum_lanes4(a0, a1, a2, a3, sums);
    const int32_t valid = rows - r < 4 ? rows - r : 4;
    for (int32_t i = 0; i < valid; ++i) acc[r + i] = sums[i];
  }
}

// Dense layers: the offset input once, then the rows in output-stage chunks.
CFN_VNNI_TARGET void dense_vnni(const spec::Layer& layer, const QuantizedLayer& q, const OutputStage& emit,
                                const int8_t* in, int8_t* out) {
  const int32_t n = layer.in_c;
  const int32_t input_offset = -q.input_zero_point;
  const bool vector_emit = channels_vectorisable(q, layer.out_c);
  alignas(64) uint8_t x[kMaxWidened + 64];
  for (int32_t i = 0; i < n; ++i) x[i] = static_cast<uint8_t>(int32_t{in[i]} + input_offset);  // in [0, 255]
  for (int32_t i = n; i < (n / 64 + 1) * 64; ++i) x[i] = 0;
  for (int32_t first = 0; first < layer.out_c; first += kEmitChunk) {
    const int32_t count = layer.out_c - first < kEmitChunk ? layer.out_c - first : kEmitChunk;
    int32_t acc[kEmitChunk];
    dot_rows_vnni(x, q.weights + static_cast<std::size_t>(first) * static_cast<std::size_t>(n), n, count, acc);
    emit_run<Build::Vnni>(emit, vector_emit, acc, first, count, out + first);
  }
}

// Convolutions with few output pixels, where laying the weights out for the channel lanes
// would cost more than the layer: each pixel's window as offset bytes (0 at padded taps),
// then its dot products with every filter as a dense layer's rows.
CFN_VNNI_TARGET void conv2d_vnni_columns(const spec::Layer& layer, const QuantizedLayer& q, const OutputStage& emit,
                                         const int8_t* in, int8_t* out) {
  const int32_t k = layer.kernel;
  const int32_t in_c = layer.in_c;
  const int32_t out_c = layer.out_c;
  const int32_t filter_size = k * k * in_c;
  const int32_t input_offset = -q.input_zero_point;
  const bool vector_emit = channels_vectorisable(q, out_c);
  alignas(64) uint8_t column[kMaxWidened + 64];
  for (int32_t i = filter_size; i < (filter_size / 64 + 1) * 64; ++i) column[i] = 0;
  int8_t* dst = out;
  for (int32_t oy = 0; oy < layer.out_h(); ++oy) {
    for (int32_t ox = 0; ox < layer.out_w(); ++ox) {
      im2col(layer, in, oy, ox, input_offset, column);
      for (int32_t first = 0; first < out_c; first += kEmitChunk) {
        const int32_t count = out_c - first < kEmitChunk ? out_c - first : kEmitChunk;
        int32_t acc[kEmitChunk];
        dot_rows_vnni(column, q.weights + static_cast<std::size_t>(first) * static_cast<std::size_t>(filter_size),
                      filter_size, count, acc);
        emit_run<Build::Vnni>(emit, vector_emit, acc, first, count, dst + first);
      }
      dst += out_c;
    }
  }
}
#endif

// The two builds of each layer loop (see use_avx2) and the call that picks one.
#if defined(CFN_HOST_AVX2)
__attribute__((target("avx2"))) void conv2d_widened_weights_avx2(const spec::Layer& layer, const QuantizedLayer& q,
                                                                  const OutputStage& emit, const int8_t* in,
                                                                  int8_t* out, int32_t padded_size) {
  conv2d_widened_weights_body<Build::Avx2>(layer, q, emit, in, out, padded_size);
}
__attribute__((target("avx2"))) void conv2d_small_filter_avx2(const spec::Layer& layer, const QuantizedLayer& q,
                                                               const OutputStage& emit, const int8_t* in, int8_t* out) {
  conv2d_small_filter_body(layer, q, emit, in, out);
}
__attribute__((target("avx2"))) void dense_host_avx2(const spec::Layer& layer, const QuantizedLayer& q,
                                                      const OutputStage& emit, const int8_t* in, int8_t* out) {
  dense_host_body<Build::Avx2>(layer, q, emit, in, out);
}
#endif

void conv2d_widened_weights(const spec::Layer& layer, const QuantizedLayer& q, const OutputStage& emit,
                            const int8_t* in, int8_t* out, int32_t padded_size) {
#if defined(CFN_HOST_AVX2)
  if (use_avx2()) return conv2d_widened_weights_avx2(layer, q, emit, in, out, padded_size);
#endif
  conv2d_widened_weights_body<Build::Baseline>(layer, q, emit, in, out, padded_size);
}

// Only in the AVX2 build (false otherwise: the caller takes another loop). The baseline's SSE2
// has no 32-bit lane multiply (pmulld is SSE4.1); emulated, the layer was slower than the
// widened-weights loop.
bool conv2d_small_filter(const spec::Layer& layer, const QuantizedLayer& q, const OutputStage& emit, const int8_t* in,
                         int8_t* out) {
#if defined(CFN_HOST_AVX2)
  if (use_avx2()) {
    conv2d_small_filter_avx2(layer, q, emit, in, out);
    return true;
  }
#else
  (void)layer;
  (void)q;
  (void)emit;
  (void)in;
  (void)out;
#endif
  return false;
}

void dense_host(const spec::Layer& layer, const QuantizedLayer& q, const OutputStage& emit, const int8_t* in,
                int8_t* out) {
#if defined(CFN_HOST_AVX2)
  if (use_vnni() && layer.in_c <= kMaxWidened && inputs_at_or_above(in, layer.in_c, q.input_zero_point)) {
    return dense_vnni(layer, q, emit, in, out);
  }
  if (use_avx2()) return dense_host_avx2(layer, q, emit, in, out);
#endif
  dense_host_body<Build::Baseline>(layer, q, emit, in, out);
}
#endif

}  // namespace

#if !defined(__ARM_FEATURE_DSP)
void set_host_kernels(HostKernels kernels) {
#if defined(CFN_HOST_AVX2)
  g_cap = kernels == HostKernels::Vnni ? HostKernels::Auto : kernels;
#else
  (void)kernels;
#endif
}

HostKernels host_kernels() {
#if defined(CFN_HOST_AVX2)
  if (use_vnni()) return HostKernels::Vnni;
  return use_avx2() ? HostKernels::Avx2 : HostKernels::Baseline;
#else
  return HostKernels::Baseline;
#endif
}

bool host_cpu_has_vnni() {
#if defined(CFN_HOST_AVX2)
  return cpu_has_vnni();
#else
  return false;
#endif
}
#endif

Status conv2d(const spec::Layer& layer, const QuantizedLayer& q, const int8_t* in, int8_t* out) {
  if (in == nullptr || out == nullptr) return Status::NullPointer;
  if (layer.op != spec::Op::Conv2d) return Status::BadShape;
  const Status s = check_layer(layer, q);
  if (s != Status::Ok) return s;

  const int32_t out_h = layer.out_h();
  const int32_t out_w = layer.out_w();
  const int32_t k = layer.kernel;
  const int32_t in_c = layer.in_c;
  const int32_t out_c = layer.out_c;
  const int32_t filter_size = k * k * in_c;
  const int32_t input_offset = -q.input_zero_point;
  const OutputStage emit = output_stage(layer, q);
#if defined(__ARM_FEATURE_DSP)
  alignas(8) int16_t column[kMaxWidened];
  int8_t column8[kMaxWidened];
  const bool widen = filter_size <= kMaxWidened;
  const int8_t pad_value = static_cast<int8_t>(q.input_zero_point);
#else
  int16_t column[kMaxWidened + kWidenBlock];
  const bool widen = filter_size <= kMaxWidened;
  // filter_size rounded up to the vector block; the column is 0 beyond filter_size.
  const int32_t padded_size = (filter_size + kWidenBlock - 1) / kWidenBlock * kWidenBlock;
#if defined(CFN_HOST_AVX2)
  if (use_vnni() && filter_size <= kMaxWidened && inputs_at_or_above(in, layer.in_size(), q.input_zero_point)) {
    if (conv_vnni_fits(layer) && out_h * out_w >= kVnniLanesMinPixels) {
      conv2d_vnni(layer, q, emit, in, out);
    } else {
      conv2d_vnni_columns(layer, q, emit, in, out);
    }
    return Status::Ok;
  }
#endif
  if (small_filter_fits(layer) && conv2d_small_filter(layer, q, emit, in, out)) return Status::Ok;
  if (widen && int64_t{out_c} * padded_size <= kMaxWidenedWeights) {
    conv2d_widened_weights(layer, q, emit, in, out, padded_size);
    return Status::Ok;
  }
  if (widen) {
    for (int32_t i = filter_size; i < padded_size; ++i) column[i] = 0;
  }
#endif
  int8_t* dst = out;
  for (int32_t oy = 0; oy < out_h; ++oy) {
    const int32_t y0 = oy * layer.stride - layer.pad;
    for (int32_t ox = 0; ox < out_w; ++ox) {
      const int32_t x0 = ox * layer.stride - layer.pad;
      // Clip the kernel window to the image: a padded tap is the input zero point, whose
      // contribution (zp + input_offset) * w is exactly 0, so it is skipped.
      const int32_t ky_begin = y0 < 0 ? -y0 : 0;
      const int32_t ky_end = (y0 + k > layer.in_h) ? layer.in_h - y0 : k;
      const int32_t kx_begin = x0 < 0 ? -x0 : 0;
      const int32_t kx_end = (x0 + k > layer.in_w) ? layer.in_w - x0 : k;
      // One kernel row inside the image: seg_len contiguous values in the input (HWC) and in
      // every filter (OHWI), starting at tap (ky, kx_begin).
      const int32_t seg_begin = kx_begin * in_c;
      const int32_t seg_len = (kx_end - kx_begin) * in_c;
#if defined(__ARM_FEATURE_DSP)
      int32_t oc = 0;
      if (widen) {
        // im2col: the window as int8 (the input zero point at padded taps, so that x + offset
        // is 0 there), then widened once to int16 for all output channels.
        const int32_t row_len = k * in_c;
        for (int32_t ky = 0; ky < k; ++ky) {
          int8_t* col = column8 + ky * row_len;
          if (ky < ky_begin || ky >= ky_end) {
            for (int32_t i = 0; i < row_len; ++i) col[i] = pad_value;
            continue;
          }
          const int8_t* src = in + ((y0 + ky) * layer.in_w + x0) * in_c + seg_begin;
          for (int32_t i = 0; i < seg_begin; ++i) col[i] = pad_value;
          for (int32_t i = 0; i < seg_len; ++i) col[seg_begin + i] = src[i];
          for (int32_t i = seg_begin + seg_len; i < row_len; ++i) col[i] = pad_value;
        }
        widen_reordered(column8, filter_size, input_offset, column);
        for (; oc + 2 <= out_c; oc += 2) {
          int32_t acc[2];
          dot2_widened(column, q.weights + static_cast<std::size_t>(oc) * static_cast<std::size_t>(filter_size),
                       filter_size, filter_size, acc);
          for (int32_t r = 0; r < 2; ++r) {
            *dst++ = emit(acc[r], oc + r);
          }
        }
        for (; oc < out_c; ++oc) {
          const int32_t acc = dot1_widened(
              column, q.weights + static_cast<std::size_t>(oc) * static_cast<std::size_t>(filter_size), filter_size);
          *dst++ = emit(acc, oc);
        }
        continue;
      }
      for (; oc + 4 <= out_c; oc += 4) {
        int32_t acc[4] = {0, 0, 0, 0};
        const int8_t* filter = q.weights + static_cast<std::size_t>(oc) * static_cast<std::size_t>(filter_size);
        for (int32_t ky = ky_begin; ky < ky_end; ++ky) {
          const int32_t base = ((y0 + ky) * layer.in_w + x0) * in_c + seg_begin;
          dot4(in + base, filter + ky * k * in_c + seg_begin, filter_size, seg_len, input_offset, acc);
        }
        for (int32_t r = 0; r < 4; ++r) {
          *dst++ = emit(acc[r], oc + r);
        }
      }
      for (; oc < out_c; ++oc) {
        int32_t acc = 0;
        const int8_t* filter = q.weights + static_cast<std::size_t>(oc) * static_cast<std::size_t>(filter_size);
        for (int32_t ky = ky_begin; ky < ky_end; ++ky) {
          const int32_t base = ((y0 + ky) * layer.in_w + x0) * in_c + seg_begin;
          acc = dot1(in + base, filter + ky * k * in_c + seg_begin, seg_len, input_offset, acc);
        }
        *dst++ = emit(acc, oc);
      }
#else
      if (widen) {
        im2col(layer, in, oy, ox, input_offset, column);
        // A dot product may run on to the padded length (the column is 0 there: no scalar
        // tail) while the bytes it reads past its filter still lie inside the weights array
        // (the next filters); otherwise it takes the exact length.
        const int64_t weights_end = int64_t{out_c} * filter_size;
        int32_t oc = 0;
        for (; oc + 4 <= out_c; oc += 4) {
          const int8_t* filter = q.weights + static_cast<std::size_t>(oc) * static_cast<std::size_t>(filter_size);
          const bool pad_ok = int64_t{oc + 3} * filter_size + padded_size <= weights_end;
          int32_t acc[4];
          dot_widened4(column, filter, filter_size, pad_ok ? padded_size : filter_size, acc);
          for (int32_t r = 0; r < 4; ++r) {
            *dst++ = emit(acc[r], oc + r);
          }
        }
        for (; oc < out_c; ++oc) {
          const int8_t* filter = q.weights + static_cast<std::size_t>(oc) * static_cast<std::size_t>(filter_size);
          const int32_t n = int64_t{oc} * filter_size + padded_size <= weights_end ? padded_size : filter_size;
          *dst++ = emit(dot_widened(column, filter, n), oc);
        }
      } else {
        for (int32_t oc = 0; oc < out_c; ++oc) {
          const int8_t* filter = q.weights + static_cast<std::size_t>(oc) * static_cast<std::size_t>(filter_size);
          int32_t acc = 0;
          for (int32_t ky = ky_begin; ky < ky_end; ++ky) {
            const int32_t base = ((y0 + ky) * layer.in_w + x0) * in_c + seg_begin;
            acc += dot_direct(in + base, filter + ky * k * in_c + seg_begin, seg_len, input_offset);
          }
          *dst++ = emit(acc, oc);
        }
      }
#endif
    }
  }
  return Status::Ok;
}

Status dense(const spec::Layer& layer, const QuantizedLayer& q, const int8_t* in, int8_t* out) {
  if (in == nullptr || out == nullptr) return Status::NullPointer;
  if (layer.op != spec::Op::Dense) return Status::BadShape;
  const Status s = check_layer(layer, q);
  if (s != Status::Ok) return s;

  const OutputStage emit = output_stage(layer, q);
#if defined(__ARM_FEATURE_DSP)
  const int32_t n = layer.in_c;
  const int32_t input_offset = -q.input_zero_point;
  const int8_t* w = q.weights;
  int32_t o = 0;
  if (n <= kMaxWidened) {
    alignas(8) int16_t widened[kMaxWidened];
    widen_reordered(in, n, input_offset, widened);
    for (; o + 2 <= layer.out_c; o += 2) {
      int32_t acc[2];
      dot2_widened(widened, w, n, n, acc);
      w += 2 * n;
      out[o] = emit(acc[0], o);
      out[o + 1] = emit(acc[1], o + 1);
    }
    for (; o < layer.out_c; ++o) {
      out[o] = emit(dot1_widened(widened, w, n), o);
      w += n;
    }
    return Status::Ok;
  }
  for (; o + 4 <= layer.out_c; o += 4) {
    int32_t acc[4] = {0, 0, 0, 0};
    dot4(in, w, n, n, input_offset, acc);
    w += 4 * n;
    for (int32_t r = 0; r < 4; ++r) out[o + r] = emit(acc[r], o + r);
  }
  for (; o < layer.out_c; ++o) {
    out[o] = emit(dot1(in, w, n, input_offset, 0), o);
    w += n;
  }
#else
  dense_host(layer, q, emit, in, out);
#endif
  return Status::Ok;
}

void relu(int8_t* data, int32_t count, int32_t zero_point) {
  if (data == nullptr) return;
  const int8_t floor = static_cast<int8_t>(zero_point < kInt8Min ? kInt8Min : (zero_point > kInt8Max ? kInt8Max : zero_point));
  for (int32_t i = 0; i < count; ++i) {
    if (data[i] < floor) data[i] = floor;
  }
}

Status run_layer(const spec::Layer& layer, const QuantizedLayer& q, const int8_t* in, int8_t* out) {
  switch (layer.op) {
    case spec::Op::Conv2d: return conv2d(layer, q, in, out);
    case spec::Op::Dense: return dense(layer, q, in, out);
  }
  return Status::BadShape;
}

}  // namespace cfn::nn
