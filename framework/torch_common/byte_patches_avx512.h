// AVX-512 kernels for the image encoder's first layer: one image's 3x3 patches straight from
// uint8 frames (channels-last, as the demonstrations and the environment give them, or NCHW),
// each byte as byte / 255 in float, or that float rounded to bfloat16. They write exactly what
// the scalar loops in onednn_encoder.cpp write; the encoder picks them at run time.
#pragma once

#include <cstdint>

#if defined(__GNUC__) && defined(__x86_64__)
#define PRIORLAB_BYTE_PATCHES_AVX512 1

namespace priorlab::nn::avx512 {

// The first layer's geometry as the kernels read it: a 3x3 window over ic channels with
// 3 * ic <= 32 (the paper's 9 channels are 27 bytes), an ih x iw input, oh x ow patches.
struct BytePatchGeometry {
  std::int64_t ic, ih, iw, oh, ow, stride;
  std::int64_t patch() const { return 9 * ic; }
};

// Whether this CPU has AVX-512 F, BW, VL and VBMI (the byte permute), and, for bfloat16
// patches, AVX512_BF16's conversion. The float kernels contain no bf16 instruction.
bool cpu_supports(bool bf16);

// One image's patches, oh * ow rows of 9 * ic columns in the weights' (c, kh, kw) order at q;
// a bfloat16 patch is stored as its 16 bits.
void patches_nhwc(const std::uint8_t* image, const BytePatchGeometry& g, float* q);
void patches_nhwc(const std::uint8_t* image, const BytePatchGeometry& g, std::uint16_t* q);
// The same from NCHW bytes; needs (ow - 1) * stride + 4 <= iw and ic * ih * iw < 2^31 (each run
// of 3 bytes is gathered as a 4-byte word).
void patches_nchw(const std::uint8_t* image, const BytePatchGeometry& g, float* q);
void patches_nchw(const std::uint8_t* image, const BytePatchGeometry& g, std::uint16_t* q);

}  // namespace priorlab::nn::avx512

#endif
