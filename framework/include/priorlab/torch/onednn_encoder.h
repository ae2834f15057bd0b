// The image encoder's convolution stack on the CPU through oneDNN primitives called directly, as
// one autograd node (forward, and backward to the weights and biases).
//
// Why: the encoder is nearly all of an update's arithmetic (docs/reference/paper.md, LibTorch),
// and LibTorch 1.13 calls oneDNN's convolutions with a reorder of every
// weight and activation on the way in and out and a separate ReLU pass. Here every layer is
// im2col + one matmul with the ReLU fused (oneDNN's matmul runs these shapes faster than its direct
// convolutions: docs/agents.md, "Measured"), activations stay NHWC throughout, each layer computes only
// the part of its output the layer above reads (80x80 input -> 23x23 -> 11x11 -> 5x5 -> 2x2
// instead of 26 -> 12 -> 5 -> 2: the last 11 rows and columns of the image never reach the
// features), and the first layer's patches are shared by every network that reads the same
// observation tensor. Same arithmetic, other summation order: forward and every gradient agree
// with the torch path run in double precision to 5e-5 (tests/framework/torch_common), closer than
// the torch path in float does.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <torch/torch.h>

namespace priorlab::nn {

enum class EncoderBackend { torch, onednn };

// The arithmetic of the encoder's matmuls. bf16 (opt-in, the onednn backend only): patches,
// weights and gradients enter each matmul rounded to bfloat16 (nearest even), the products are
// accumulated and written in float, and everything outside the matmuls (the parameters, Adam,
// the ReLU masks, pooling, col2im, the bias sums) stays float. About twice the matmul rate on a
// CPU with AVX512_BF16; it changes the learning's bits (docs/agents.md: how much it changes what
// is learned).
enum class Precision { fp32, bf16 };
// "fp32" or "bf16"; anything else throws naming `what` (a config field).
Precision parse_precision(const std::string& name, const std::string& what);
// Whether this CPU runs bf16 matmuls natively (oneDNN's effective ISA includes AVX512_BF16).
bool bf16_supported();
// Throws naming `what` unless bf16 can run here (CPU and backend).
void require_bf16(const std::string& what);
// What a component that offers bf16 encoders checks before it builds them: image observations
// (vector ones have no encoder to round), a CPU device, and require_bf16. `what` names the
// config field ("actor_critic: encoder_precision").
void require_bf16_encoders(const std::string& what, bool image, bool on_cpu);

// The implementation image encoders use on the CPU: PRIORLAB_ENCODER_BACKEND=torch|onednn at
// start-up (default onednn; a run's stage sets it from the manifest's encoder_backend), or
// set_encoder_backend. CUDA tensors always take the torch path.
EncoderBackend encoder_backend();
void set_encoder_backend(EncoderBackend backend);
const char* encoder_backend_name(EncoderBackend backend);

// Whether the first layer's patches from bytes take the AVX-512 kernels where the CPU has them
// (AVX-512 VBMI; a 3x3 kernel of at most 10 channels): the default. The same bits either way;
// PRIORLAB_BYTE_PATCHES=scalar at start-up (a run's stage sets it from the manifest's
// byte_patches, and portable kernels always do), or set_vectorised_byte_patches(false), keeps the
// scalar loops.
bool vectorised_byte_patches();
void set_vectorised_byte_patches(bool on);

// Whether a batch's rows come out of the encoder with the same bits when the batch is split in two
// (each half through its own matmuls) as when it goes whole: true where oneDNN's matmuls run its
// AVX-512 kernels, which sum every output along k alone whatever the rows; not on its AVX2
// kernels, whose results for a row depend on the batch around it (the two-thread test showed it
// on an AVX2-only EPYC). The side-by-side update splits the target's encoder only where true.
bool rows_independent_of_batch();

// While one of these lives on a thread, image encoders there that read the same input tensor
// share its first-layer patches (ActorCritic::update holds one: the policy, Q1, Q2 and V read
// the same batch s). The holder promises not to write to those tensors meanwhile: writes through
// data_ptr() are invisible to torch's version counter. Outside a scope nothing is shared.
class SharedFirstLayer {
 public:
  SharedFirstLayer();
  ~SharedFirstLayer();
  SharedFirstLayer(const SharedFirstLayer&) = delete;
  SharedFirstLayer& operator=(const SharedFirstLayer&) = delete;
  static std::int64_t hits();  // patches answered from the shared entry on this thread (tests)
};

// conv (valid padding, square kernel, the given stride) -> ReLU, for each (weight, bias) pair of
// `params`, then global average pooling: (N, C, H, W) CPU tensor -> (N, C_out). x is float in any
// memory format, or uint8 (read as value / 255, NCHW). Differentiable in the parameters, not in
// x (x must not require grad). `precision` as above.
torch::Tensor onednn_conv_encoder(const torch::Tensor& x, const std::vector<torch::Tensor>& params,
                                  const std::vector<std::int64_t>& strides,
                                  Precision precision = Precision::fp32);

}  // namespace priorlab::nn
