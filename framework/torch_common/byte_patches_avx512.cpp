// The image encoder's first-layer patches from uint8 frames in AVX-512: the only intrinsics in
// torch_common, kept out of onednn_encoder.cpp so that the encoder reads as the algorithm.
#include "byte_patches_avx512.h"

#ifdef PRIORLAB_BYTE_PATCHES_AVX512

#include <immintrin.h>

#include <type_traits>

namespace priorlab::nn::avx512 {

namespace {

// The first layer's patches from bytes, vectorised: one image's patches, exactly as the scalar
// loops in onednn_encoder.cpp write them. The bytes of a patch are put in the weights' (c, kh, kw) column
// order in two registers, and each 16 of them become floats divided by 255: the same correctly rounded
// quotient the table holds (every byte value is checked in the exact comparisons of
// OneDnnEncoder.ChannelsLastBytesGiveExactlyTheNchwResult, OneDnnEncoderBf16.StaysWithin... and
// the golden runs). bf16 rounds that quotient to nearest even with vcvtneps2bf16, which differs
// from c10's rounding only on denormals and NaNs, and k / 255 is neither. The speed-up on a prior's fit:
// docs/priors.md.
// GCC 12 takes the intrinsics' deliberately undefined pass-through lanes for uninitialised
// values, hence the pragmas; the float instantiations have no bf16 instruction in them, so they
// run where AVX512_BF16 is absent.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wuninitialized"
#define PRIORLAB_PATCH_TARGET __attribute__((target("avx512f,avx512bw,avx512vl,avx512vbmi,avx512bf16")))

// A patch's first `columns` (<= 128) bytes, in column order in two registers, to floats / 255
// (or those rounded to bf16) at q.
template <class T>
PRIORLAB_PATCH_TARGET inline void store_patch(const __m512i (&bytes)[2], std::int64_t columns, T* q) {
  const std::int64_t groups = (columns + 15) / 16;
  const __mmask16 tail = static_cast<__mmask16>((1u << (columns - 16 * (groups - 1))) - 1);
  const __m512 scale = _mm512_set1_ps(255.0f);
  for (std::int64_t g = 0; g < groups; ++g) {
    __m128i sixteen;
    switch (g & 3) {
      case 0:
        sixteen = _mm512_castsi512_si128(bytes[g >> 2]);
        break;
      case 1:
        sixteen = _mm512_extracti32x4_epi32(bytes[g >> 2], 1);
        break;
      case 2:
        sixteen = _mm512_extracti32x4_epi32(bytes[g >> 2], 2);
        break;
      default:
        sixteen = _mm512_extracti32x4_epi32(bytes[g >> 2], 3);
        break;
    }
    const __m512 f = _mm512_div_ps(_mm512_cvtepi32_ps(_mm512_cvtepu8_epi32(sixteen)), scale);
    const __mmask16 m = g + 1 < groups ? __mmask16(0xffff) : tail;
    if constexpr (std::is_same_v<T, float>)
      _mm512_mask_storeu_ps(q + 16 * g, m, f);
    else
      _mm256_mask_storeu_epi16(q + 16 * g, m, reinterpret_cast<__m256i>(_mm512_cvtneps_pbh(f)));
  }
}

// Channels-last bytes: a window row is 3 * ic contiguous bytes. The three rows of a patch are
// loaded into one 96-byte pair of registers (row kh at byte 32 * kh) and one byte permute per 64
// columns orders them.
template <class T>
PRIORLAB_PATCH_TARGET void nhwc(const std::uint8_t* image, const BytePatchGeometry& l, T* q) {
  alignas(64) std::uint8_t order[128] = {};
  for (std::int64_t c = 0; c < l.ic; ++c)
    for (std::int64_t kh = 0; kh < 3; ++kh)
      for (std::int64_t kw = 0; kw < 3; ++kw)
        order[(c * 3 + kh) * 3 + kw] = static_cast<std::uint8_t>(kh * 32 + kw * l.ic + c);
  const __m512i low = _mm512_load_si512(order), high = _mm512_load_si512(order + 64);
  const __mmask32 row = static_cast<__mmask32>((std::uint64_t{1} << (3 * l.ic)) - 1);
  const std::int64_t columns = l.patch(), line = l.iw * l.ic;
  std::int64_t at = 0;  // the patch's first column in the image's patch matrix
  for (std::int64_t oy = 0; oy < l.oh; ++oy) {
    const std::uint8_t* top = image + oy * l.stride * line;
    for (std::int64_t ox = 0; ox < l.ow; ++ox, at += columns) {
      const std::uint8_t* r = top + ox * l.stride * l.ic;
      const __m512i rows01 = _mm512_inserti64x4(_mm512_castsi256_si512(_mm256_maskz_loadu_epi8(row, r)),
                                                _mm256_maskz_loadu_epi8(row, r + line), 1);
      const __m512i rows2 = _mm512_castsi256_si512(_mm256_maskz_loadu_epi8(row, r + 2 * line));
      const __m512i bytes[2] = {_mm512_permutex2var_epi8(rows01, low, rows2),
                                _mm512_permutex2var_epi8(rows01, high, rows2)};
      store_patch(bytes, columns, q + at);
    }
  }
}

// NCHW bytes: a patch is 3 * ic runs of 3 bytes, run (c, kh) in plane c, row kh. One gather of
// a 4-byte word per run (two gathers for the paper's 27 runs) and a byte permute that drops each
// word's fourth byte give the patch's bytes in column order (Zen's gathers are slow,
// but the scalar loop is slower).
template <class T>
PRIORLAB_PATCH_TARGET void nchw(const std::uint8_t* image, const BytePatchGeometry& l, T* q) {
  const std::int64_t runs = 3 * l.ic, columns = l.patch();
  alignas(64) std::int32_t offset[32] = {};
  for (std::int64_t c = 0; c < l.ic; ++c)
    for (std::int64_t kh = 0; kh < 3; ++kh)
      offset[c * 3 + kh] = static_cast<std::int32_t>((c * l.ih + kh) * l.iw);
  alignas(64) std::uint8_t order[128] = {};  // column o: byte o % 3 of run o / 3's word
  for (std::int64_t o = 0; o < columns; ++o) order[o] = static_cast<std::uint8_t>(o / 3 * 4 + o % 3);
  const __m512i first = _mm512_load_si512(offset), second = _mm512_load_si512(offset + 16);
  const __m512i low = _mm512_load_si512(order), high = _mm512_load_si512(order + 64);
  const __mmask16 more = runs > 16 ? static_cast<__mmask16>((1u << (runs - 16)) - 1) : __mmask16(0);
  for (std::int64_t oy = 0; oy < l.oh; ++oy)
    for (std::int64_t ox = 0; ox < l.ow; ++ox, q += columns) {
      const __m512i at = _mm512_set1_epi32(static_cast<std::int32_t>(oy * l.stride * l.iw + ox * l.stride));
      const __m512i words0 = _mm512_i32gather_epi32(_mm512_add_epi32(first, at), image, 1);
      const __m512i words1 =
          _mm512_mask_i32gather_epi32(_mm512_setzero_si512(), more, _mm512_add_epi32(second, at), image, 1);
      const __m512i bytes[2] = {_mm512_permutex2var_epi8(words0, low, words1),
                                _mm512_permutex2var_epi8(words0, high, words1)};
      store_patch(bytes, columns, q);
    }
}

#pragma GCC diagnostic pop

}  // namespace

bool cpu_supports(bool bf16) {
  static const bool base = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
                           __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512vbmi");
  static const bool with_bf16 = base && __builtin_cpu_supports("avx512bf16");
  return bf16 ? with_bf16 : base;
}

void patches_nhwc(const std::uint8_t* image, const BytePatchGeometry& g, float* q) { nhwc(image, g, q); }
void patches_nhwc(const std::uint8_t* image, const BytePatchGeometry& g, std::uint16_t* q) {
  nhwc(image, g, q);
}
void patches_nchw(const std::uint8_t* image, const BytePatchGeometry& g, float* q) { nchw(image, g, q); }
void patches_nchw(const std::uint8_t* image, const BytePatchGeometry& g, std::uint16_t* q) {
  nchw(image, g, q);
}

}  // namespace priorlab::nn::avx512

#endif
