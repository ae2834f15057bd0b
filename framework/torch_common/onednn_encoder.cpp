#include "priorlab/torch/onednn_encoder.h"

#include <array>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <tuple>
#include <type_traits>
#include <unordered_map>
#include <vector>

#include <ATen/Parallel.h>
#include <oneapi/dnnl/dnnl.hpp>
#include "byte_patches_avx512.h"
#include "matmul_census.h"
#include "onednn_common.h"
#include "priorlab/torch/vector_clones.h"

namespace priorlab::nn {

dnnl::engine& cpu_engine() {
  static dnnl::engine engine(dnnl::engine::kind::cpu, 0);
  return engine;
}

dnnl::stream& cpu_stream() {
  thread_local dnnl::stream stream(cpu_engine());
  return stream;
}

dnnl::primitive_attr relu_attr() {
  dnnl::post_ops ops;
  ops.append_eltwise(1.0f, dnnl::algorithm::eltwise_relu, 0.0f, 0.0f);
  dnnl::primitive_attr attr;
  attr.set_post_ops(ops);
  return attr;
}

namespace {

using tag = dnnl::memory::format_tag;
using dt = dnnl::memory::data_type;
using dims = dnnl::memory::dims;

EncoderBackend initial_backend() {
  const char* env = std::getenv("PRIORLAB_ENCODER_BACKEND");
  if (env == nullptr || *env == '\0' || std::strcmp(env, "onednn") == 0) return EncoderBackend::onednn;
  if (std::strcmp(env, "torch") == 0) return EncoderBackend::torch;
  throw std::runtime_error(std::string("PRIORLAB_ENCODER_BACKEND: '") + env +
                           "' is not one of torch, onednn");
}

bool& vectorised_byte_patches_setting() {
  static bool on = [] {
    const char* env = std::getenv("PRIORLAB_BYTE_PATCHES");
    if (env == nullptr || *env == '\0' || std::strcmp(env, "vectorised") == 0) return true;
    if (std::strcmp(env, "scalar") == 0) return false;
    throw std::runtime_error(std::string("PRIORLAB_BYTE_PATCHES: '") + env +
                             "' is not one of vectorised, scalar");
  }();
  return on;
}

EncoderBackend& backend_setting() {
  static EncoderBackend backend = initial_backend();
  return backend;
}

// One layer's geometry. Activations are NHWC, i.e. a row-major (n * oh * ow, channels) matrix.
// oh x ow is the part of the layer's output that the layer above reads, which can be less than
// the whole map: a stride-2 k3 layer on a 12x12 map reads rows 0-10 only, so row 11 of its input
// is never needed (the encoder's 80x80 input needs only 69x69: 80 -> 23 -> 11 -> 5 -> 2 instead
// of 80 -> 26 -> 12 -> 5 -> 2, a fifth less work in the first two layers, same result).
// ih x iw is the input as it is stored: the tensor's for the first layer, the cropped output of
// the layer below for the others.
struct Layer {
  std::int64_t n, ic, oc, k, stride, ih, iw, oh, ow;
  bool input_grad;     // the layer below needs d/d(input): false for the first layer
  bool bytes = false;  // the input is a uint8 NCHW batch read as value / 255 (first layer only)
  bool bf16 = false;   // patches, weights and output gradients enter the matmuls as bfloat16
  std::int64_t rows() const { return n * oh * ow; }
  std::int64_t patch() const { return k * k * ic; }
  // Patch columns in the weights' own (c, kh, kw) order, so the OIHW weight is the matmul's
  // operand as it is, when the patch matrix is the smaller of the two (the last layer: 128 rows
  // against 256 weight rows at batch 32); else in (kh, kw, c) order, where one window row is one
  // contiguous run of the NHWC input, and the weight is permuted to match.
  // A uint8 NCHW input is read in the weights' order too: there one window row of one channel
  // is k consecutive bytes.
  bool weight_order() const { return bytes || rows() < oc; }
  auto key() const { return std::make_tuple(n, ic, oc, k, stride, ih, iw, oh, ow, input_grad, bytes, bf16); }
  dt operand() const { return bf16 ? dt::bf16 : dt::f32; }
  torch::ScalarType operand_type() const { return bf16 ? torch::kBFloat16 : torch::kFloat; }
};

dnnl::memory memory_of(const dnnl::memory::desc& md, const torch::Tensor& t) {
  return dnnl::memory(md, cpu_engine(), t.data_ptr());
}

// A layer as im2col + matmul: patches P (rows, k*k*ic), weights W (oc, k*k*ic) with columns in
// the same order. Forward Y = relu(P W^T + b); backward dW = dY^T P, dP = dY W. oneDNN's direct
// convolutions on these shapes run slower than the same arithmetic as matmuls (docs/agents.md,
// "Measured"), and im2col/col2im in (kh, kw, c) order are a few contiguous copies. In bf16 the operands (P,
// W, dY) are bfloat16 and every result (Y, dW, dP) float: oneDNN accumulates in float either way.
struct MatmulPlan {
  explicit MatmulPlan(const Layer& l) : layer(l) {
    const std::int64_t m = l.rows(), kd = l.patch(), oc = l.oc;
    const dt in = l.operand();
    patches = dnnl::memory::desc({m, kd}, in, tag::ab);
    weights_t = dnnl::memory::desc({kd, oc}, in, dims{1, kd});  // W seen transposed
    bias = dnnl::memory::desc({1, oc}, dt::f32, tag::ab);
    out = dnnl::memory::desc({m, oc}, dt::f32, tag::ab);
    fwd = dnnl::matmul(dnnl::matmul::primitive_desc(dnnl::matmul::desc(patches, weights_t, bias, out),
                                                    relu_attr(), cpu_engine()));
  }
  void make_backward() {
    if (bwd_weights) return;
    const Layer& l = layer;
    const std::int64_t m = l.rows(), kd = l.patch(), oc = l.oc;
    const dt in = l.operand();
    grad_t = dnnl::memory::desc({oc, m}, in, dims{1, oc});  // dY seen transposed
    grad = dnnl::memory::desc({m, oc}, in, tag::ab);
    weights = dnnl::memory::desc({oc, kd}, in, tag::ab);
    grad_weights = dnnl::memory::desc({oc, kd}, dt::f32, tag::ab);
    grad_patches = dnnl::memory::desc({m, kd}, dt::f32, tag::ab);
    bwd_weights = dnnl::matmul(
        dnnl::matmul::primitive_desc(dnnl::matmul::desc(grad_t, patches, grad_weights), cpu_engine()));
    if (l.input_grad)
      bwd_data = dnnl::matmul(
          dnnl::matmul::primitive_desc(dnnl::matmul::desc(grad, weights, grad_patches), cpu_engine()));
  }
  Layer layer;
  dnnl::memory::desc patches, weights_t, bias, out, grad_t, grad, weights, grad_weights, grad_patches;
  dnnl::matmul fwd;
  std::optional<dnnl::matmul> bwd_weights, bwd_data;
};

// Keyed by the geometry and the thread count the primitive was made for: oneDNN fixes a
// primitive's threads when it makes it, and a pass run side by side with another
// (run_side_by_side) must not split itself again.
struct Plans {
  std::map<std::pair<decltype(std::declval<Layer>().key()), int>, std::shared_ptr<MatmulPlan>> matmul;
};

// Per thread: in oneDNN's default build all primitives share one scratchpad, so a primitive may
// only run in the thread that created it (two ensemble members fitted side by side on one
// shared plan computed NaNs).
Plans& plans() {
  thread_local Plans p;
  return p;
}

std::shared_ptr<MatmulPlan> plan_for(const Layer& l, bool backward) {
  auto& slot = plans().matmul[{l.key(), at::get_num_threads()}];
  if (!slot) slot = std::make_shared<MatmulPlan>(l);
  if (backward) slot->make_backward();
  return slot;
}

// Images are independent (their patches and their input pixels are their own), so with more than
// one torch thread they are split between the threads; each element is still computed as alone.
template <class F>
void for_each_image(const Layer& l, F f) {
  if (l.n < 2) {
    for (std::int64_t n = 0; n < l.n; ++n) f(n);
    return;
  }
  at::parallel_for(0, l.n, 1, [&](std::int64_t begin, std::int64_t end) {
    for (std::int64_t n = begin; n < end; ++n) f(n);
  });
}

// Every window row (patch, kh) of a layer: f(at, pixel, kh) with `at` the row's offset in a
// (kh, kw, c)-ordered patch matrix (the patch's start + kh * k * ic) and `pixel` the offset of its
// first input pixel's channel 0 in the NHWC input. The row is k * ic consecutive values in both.
template <class F>
void for_each_window_row(const Layer& l, F f) {
  const std::int64_t run = l.k * l.ic;
  for_each_image(l, [&](std::int64_t n) {
    std::int64_t at = n * l.oh * l.ow * l.k * run;
    for (std::int64_t oy = 0; oy < l.oh; ++oy)
      for (std::int64_t ox = 0; ox < l.ow; ++ox)
        for (std::int64_t kh = 0; kh < l.k; ++kh, at += run)
          f(at, ((n * l.ih + oy * l.stride + kh) * l.iw + ox * l.stride) * l.ic, kh);
  });
}

// Where entry (kh, kw, c) of a patch row lands in the weights' (c, kh, kw) column order.
std::int64_t weight_column(const Layer& l, std::int64_t kh, std::int64_t kw, std::int64_t c) {
  return (c * l.k + kh) * l.k + kw;
}

// A patch entry as the matmul reads it: the float itself, or rounded to bfloat16 (nearest even).
template <class T>
T operand(float v) {
  if constexpr (std::is_same_v<T, float>)
    return v;
  else
    return T(v);
}

PRIORLAB_VECTOR_CLONES
void to_bf16(c10::BFloat16* __restrict to, const float* __restrict from, std::int64_t n) {
  for (std::int64_t j = 0; j < n; ++j) to[j] = c10::BFloat16(from[j]);
}

template <class T>
torch::Tensor im2col_as(const torch::Tensor& act, const Layer& l) {
  auto patches = torch::empty({l.rows(), l.patch()}, l.operand_type());
  const float* a = act.data_ptr<float>();
  T* p = patches.data_ptr<T>();
  const std::int64_t run = l.k * l.ic;
  if (!l.weight_order()) {
    for_each_window_row(l, [&](std::int64_t at, std::int64_t pixel, std::int64_t) {
      if constexpr (std::is_same_v<T, float>)
        std::memcpy(p + at, a + pixel, sizeof(float) * run);
      else
        to_bf16(p + at, a + pixel, run);
    });
    return patches;
  }
  for_each_window_row(l, [&](std::int64_t at, std::int64_t pixel, std::int64_t kh) {
    T* row = p + (at - kh * run);  // the patch's first column
    for (std::int64_t kw = 0; kw < l.k; ++kw)
      for (std::int64_t c = 0; c < l.ic; ++c)
        row[weight_column(l, kh, kw, c)] = operand<T>(a[pixel + kw * l.ic + c]);
  });
  return patches;
}

torch::Tensor im2col(const torch::Tensor& act, const Layer& l) {
  return l.bf16 ? im2col_as<c10::BFloat16>(act, l) : im2col_as<float>(act, l);
}

PRIORLAB_VECTOR_CLONES
void add_into(float* __restrict to, const float* __restrict from, std::int64_t n) {
  for (std::int64_t j = 0; j < n; ++j) to[j] += from[j];
}

// The first layer's patches from a uint8 NCHW batch, each byte as byte / 255 rounds in float
// (what the torch path's conversion gives), in the weights' (c, kh, kw) order: a patch is k * ic
// runs of k consecutive bytes, one per (channel, window row). The rows' starts are worked out
// once per output row, and the paper's k = 3 gets an unrolled copy (the generic loop spent more
// time on its own bookkeeping than on the bytes).
template <int K, class T>
void byte_patches(const std::uint8_t* const* rows, std::int64_t runs, std::int64_t k, std::int64_t offset,
                  T* p, const T* unit) {
  const std::int64_t width = K > 0 ? K : k;
  for (std::int64_t r = 0; r < runs; ++r, p += width) {
    const std::uint8_t* src = rows[r] + offset;
    for (std::int64_t kw = 0; kw < width; ++kw) p[kw] = unit[src[kw]];
  }
}

// byte / 255 as the matmul reads it (in bf16: the float rounded, as the float path's patch would be).
template <class T>
const std::array<T, 256>& unit_table() {
  static const std::array<T, 256> unit = [] {
    std::array<T, 256> t{};
    for (int i = 0; i < 256; ++i) t[i] = operand<T>(static_cast<float>(i) / 255.0f);
    return t;
  }();
  return unit;
}

// The same patches (columns in the weight's (c, kh, kw) order) from channels-last bytes, the
// layout the demonstrations and the environment give: a window row is k * ic contiguous bytes,
// so a prior's minibatch needs no transposed copy of its frames.
#ifdef PRIORLAB_BYTE_PATCHES_AVX512
// Whether the AVX-512 kernels (byte_patches_avx512.h) can take this layer here: a 3x3 kernel
// whose window row fits one 32-byte half-register (k * ic <= 32: the paper's 9 channels are
// 27 bytes), on a CPU with AVX-512 VBMI's byte permute (and AVX512_BF16's conversion for bf16
// patches).
template <class T>
bool byte_patches_vectorised(const Layer& l) {
  return avx512::cpu_supports(!std::is_same_v<T, float>) && vectorised_byte_patches() && l.k == 3 &&
         l.k * l.ic <= 32;
}

// The NCHW kernel's gathers: at most 32 runs, and each run's 4-byte word inside its image row.
template <class T>
bool nchw_byte_patches_vectorised(const Layer& l) {
  return byte_patches_vectorised<T>(l) && (l.ow - 1) * l.stride + 4 <= l.iw &&
         l.ic * l.ih * l.iw < (std::int64_t{1} << 31);
}

avx512::BytePatchGeometry patch_geometry(const Layer& l) { return {l.ic, l.ih, l.iw, l.oh, l.ow, l.stride}; }

// The kernels' element types: float, or a bfloat16's 16 bits.
float* kernel_elements(float* p) { return p; }
std::uint16_t* kernel_elements(c10::BFloat16* p) { return reinterpret_cast<std::uint16_t*>(p); }
#endif

template <class T>
torch::Tensor im2col_bytes_nhwc(const torch::Tensor& x, const Layer& l) {
  const T* unit = unit_table<T>().data();
  auto patches = torch::empty({l.rows(), l.patch()}, l.operand_type());
  const std::uint8_t* a = x.data_ptr<std::uint8_t>();
  T* p = patches.data_ptr<T>();
  const std::int64_t kk = l.k * l.k, ic = l.ic;
#ifdef PRIORLAB_BYTE_PATCHES_AVX512
  if (byte_patches_vectorised<T>(l)) {
    for_each_image(l, [&](std::int64_t n) {
      avx512::patches_nhwc(a + n * l.ih * l.iw * ic, patch_geometry(l),
                           kernel_elements(p + n * l.oh * l.ow * l.patch()));
    });
    return patches;
  }
#endif
  for_each_image(l, [&](std::int64_t n) {
    T* q = p + n * l.oh * l.ow * l.patch();
    for (std::int64_t oy = 0; oy < l.oh; ++oy)
      for (std::int64_t ox = 0; ox < l.ow; ++ox, q += l.patch())
        for (std::int64_t kh = 0; kh < l.k; ++kh) {
          const std::uint8_t* row = a + ((n * l.ih + oy * l.stride + kh) * l.iw + ox * l.stride) * ic;
          for (std::int64_t kw = 0; kw < l.k; ++kw)
            for (std::int64_t c = 0; c < ic; ++c) q[c * kk + kh * l.k + kw] = unit[row[kw * ic + c]];
        }
  });
  return patches;
}

template <class T>
torch::Tensor im2col_bytes(const torch::Tensor& x, const Layer& l) {
  const auto& unit = unit_table<T>();
  auto patches = torch::empty({l.rows(), l.patch()}, l.operand_type());
  const std::uint8_t* a = x.data_ptr<std::uint8_t>();
  T* p = patches.data_ptr<T>();
  const std::int64_t runs = l.ic * l.k;
#ifdef PRIORLAB_BYTE_PATCHES_AVX512
  if (nchw_byte_patches_vectorised<T>(l)) {
    for_each_image(l, [&](std::int64_t n) {
      avx512::patches_nchw(a + n * l.ic * l.ih * l.iw, patch_geometry(l),
                           kernel_elements(p + n * l.oh * l.ow * l.patch()));
    });
    return patches;
  }
#endif
  for_each_image(l, [&](std::int64_t n) {
    std::vector<const std::uint8_t*> rows(static_cast<std::size_t>(runs));
    T* q = p + n * l.oh * l.ow * l.patch();
    for (std::int64_t oy = 0; oy < l.oh; ++oy) {
      for (std::int64_t c = 0; c < l.ic; ++c)
        for (std::int64_t kh = 0; kh < l.k; ++kh)
          rows[c * l.k + kh] = a + ((n * l.ic + c) * l.ih + oy * l.stride + kh) * l.iw;
      for (std::int64_t ox = 0; ox < l.ow; ++ox, q += l.patch()) {
        if (l.k == 3)
          byte_patches<3, T>(rows.data(), runs, l.k, ox * l.stride, q, unit.data());
        else
          byte_patches<0, T>(rows.data(), runs, l.k, ox * l.stride, q, unit.data());
      }
    }
  });
  return patches;
}

// The first layer's patches from bytes: read in place when channels-last, else as NCHW (copied
// to it if need be).
template <class T>
torch::Tensor byte_patches_of(const torch::Tensor& x, const Layer& l) {
  if (!x.is_contiguous() && x.is_contiguous(at::MemoryFormat::ChannelsLast))
    return im2col_bytes_nhwc<T>(x, l);
  return im2col_bytes<T>(x.contiguous(), l);
}

// col2im: every patch entry adds into the input pixel it was read from (windows overlap when the
// stride is below the kernel size).
torch::Tensor col2im(const torch::Tensor& grad_patches, const Layer& l) {
  auto grad = torch::zeros({l.n, l.ih, l.iw, l.ic});
  const float* p = grad_patches.data_ptr<float>();
  float* g = grad.data_ptr<float>();
  const std::int64_t run = l.k * l.ic;
  if (!l.weight_order()) {
    for_each_window_row(
        l, [&](std::int64_t at, std::int64_t pixel, std::int64_t) { add_into(g + pixel, p + at, run); });
    return grad;
  }
  for_each_window_row(l, [&](std::int64_t at, std::int64_t pixel, std::int64_t kh) {
    const float* row = p + (at - kh * run);
    for (std::int64_t kw = 0; kw < l.k; ++kw)
      for (std::int64_t c = 0; c < l.ic; ++c) g[pixel + kw * l.ic + c] += row[weight_column(l, kh, kw, c)];
  });
  return grad;
}

// Per output channel, a (a, b) block to (b, a): OIHW (c, kh*kw) <-> (kh*kw, c). A plain loop:
// torch's permute().contiguous() went through its generic strided copy, twice per layer and pass.
void transpose_blocks(const float* from, float* to, std::int64_t blocks, std::int64_t a, std::int64_t b) {
  for (std::int64_t o = 0; o < blocks; ++o, from += a * b, to += a * b)
    for (std::int64_t i = 0; i < a; ++i)
      for (std::int64_t j = 0; j < b; ++j) to[j * a + i] = from[i * b + j];
}

// The weight as the (oc, k*k*ic) matrix whose columns match the layer's patch order (in bf16
// rounded from the float parameter, which stays the master copy), and the gradient of that
// matrix back in the OIHW shape of the parameter.
torch::Tensor weight_matrix(const torch::Tensor& weight, const Layer& l) {
  auto w = weight.contiguous();
  torch::Tensor m;
  if (l.weight_order()) {
    m = w.view({l.oc, l.patch()});
  } else {
    m = torch::empty({l.oc, l.patch()});
    transpose_blocks(w.data_ptr<float>(), m.data_ptr<float>(), l.oc, l.ic, l.k * l.k);
  }
  if (!l.bf16) return m;
  auto b = torch::empty({l.oc, l.patch()}, torch::kBFloat16);
  to_bf16(b.data_ptr<c10::BFloat16>(), m.data_ptr<float>(), m.numel());
  return b;
}

torch::Tensor weight_gradient(const torch::Tensor& grad_matrix, const Layer& l) {
  if (l.weight_order()) return grad_matrix.view({l.oc, l.ic, l.k, l.k});
  auto g = torch::empty({l.oc, l.ic, l.k, l.k});
  transpose_blocks(grad_matrix.data_ptr<float>(), g.data_ptr<float>(), l.oc, l.k * l.k, l.ic);
  return g;
}

// Global average pooling of the last layer's (n * positions, oc) output, and its backward: each
// feature's gradient spread evenly over the positions.
torch::Tensor average_pool(const torch::Tensor& act, const Layer& l) {
  const std::int64_t positions = l.oh * l.ow;
  auto out = torch::empty({l.n, l.oc});
  const float* a = act.data_ptr<float>();
  float* o = out.data_ptr<float>();
  for (std::int64_t n = 0; n < l.n; ++n, o += l.oc) {
    for (std::int64_t c = 0; c < l.oc; ++c) o[c] = 0.0f;
    for (std::int64_t p = 0; p < positions; ++p, a += l.oc)
      for (std::int64_t c = 0; c < l.oc; ++c) o[c] += a[c];
    for (std::int64_t c = 0; c < l.oc; ++c) o[c] /= static_cast<float>(positions);
  }
  return out;
}

torch::Tensor average_pool_backward(const torch::Tensor& grad_features, const Layer& l) {
  const std::int64_t positions = l.oh * l.ow;
  auto g = grad_features.contiguous();
  auto out = torch::empty({l.rows(), l.oc});
  const float* in = g.data_ptr<float>();
  float* o = out.data_ptr<float>();
  for (std::int64_t n = 0; n < l.n; ++n, in += l.oc)
    for (std::int64_t p = 0; p < positions; ++p, o += l.oc)
      for (std::int64_t c = 0; c < l.oc; ++c) o[c] = in[c] / static_cast<float>(positions);
  return out;
}

// The first layer's patches of the last input tensor seen, while a SharedFirstLayer lives on
// this thread. In one update the policy, both Q networks and V read the same observation batch
// s, and its im2col (5.5 MB at batch 32) is the same for all four. A hit needs the same tensor
// at the same version and the same geometry; the entry holds the tensor, so its memory cannot be
// reused by another while it is cached. The version counter does not see writes through
// data_ptr() (the replay's gather writes so), hence the explicit scope: outside one nothing is
// kept. Patches are never written after im2col.
struct FirstLayerPatches {
  torch::Tensor input, patches;
  std::int64_t version = -1;
  decltype(std::declval<Layer>().key()) key;
};

struct FirstLayerSharing {
  int scopes = 0;
  std::int64_t hits = 0;
  FirstLayerPatches entry;
};

FirstLayerSharing& sharing() {
  thread_local FirstLayerSharing state;
  return state;
}

torch::Tensor first_layer_patches(const torch::Tensor& x, const Layer& l) {
  auto make = [&] {
    // Floats are read NHWC: a channels-last tensor already is; anything else is copied once.
    if (l.bytes) return l.bf16 ? byte_patches_of<c10::BFloat16>(x, l) : byte_patches_of<float>(x, l);
    return im2col(x.contiguous(at::MemoryFormat::ChannelsLast), l);
  };
  FirstLayerSharing& state = sharing();
  if (state.scopes == 0) return make();
  FirstLayerPatches& e = state.entry;
  if (e.input.defined() && e.input.is_same(x) && e.version == x._version() && e.key == l.key()) {
    ++state.hits;
    return e.patches;
  }
  e = {x, make(), x._version(), l.key()};
  return e.patches;
}

// Runs one matmul primitive; inside a census (bench update's floor) its shape and time are counted.
void execute(dnnl::matmul& mm, const std::unordered_map<int, dnnl::memory>& args,
             const census::MatmulCall& call) {
  if (!census::counting()) {
    mm.execute(cpu_stream(), args);
    return;
  }
  const auto start = std::chrono::steady_clock::now();
  mm.execute(cpu_stream(), args);
  cpu_stream().wait();
  census::record(call, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
}

// Y = relu(P W^T + b) for one layer, from its patches P.
torch::Tensor forward_layer(const Layer& l, const torch::Tensor& patches, const torch::Tensor& w,
                            const torch::Tensor& bias) {
  auto out = torch::empty({l.rows(), l.oc});
  auto plan = plan_for(l, false);
  execute(plan->fwd,
          {{DNNL_ARG_SRC, memory_of(plan->patches, patches)},
           {DNNL_ARG_WEIGHTS, memory_of(plan->weights_t, w)},
           {DNNL_ARG_BIAS, memory_of(plan->bias, bias)},
           {DNNL_ARG_DST, memory_of(plan->out, out)}},
          {l.rows(), l.patch(), l.oc, false, true, true, l.bf16, "forward"});
  return out;
}

// grad: d/d(output) after the ReLU mask, (rows, oc); w: the layer's weight matrix. Writes the
// weight gradient; returns d/d(input) as an NHWC (n, ih, iw, ic) tensor when the layer
// has an input gradient.
torch::Tensor backward_layer(const Layer& l, const torch::Tensor& patches, const torch::Tensor& w,
                             const torch::Tensor& grad, torch::Tensor* grad_weight) {
  auto plan = plan_for(l, true);
  torch::Tensor grad_in = grad;  // dY as the matmuls read it
  if (l.bf16) {
    grad_in = torch::empty({l.rows(), l.oc}, torch::kBFloat16);
    to_bf16(grad_in.data_ptr<c10::BFloat16>(), grad.data_ptr<float>(), grad.numel());
  }
  auto gw = torch::empty({l.oc, l.patch()});
  execute(*plan->bwd_weights,
          {{DNNL_ARG_SRC, memory_of(plan->grad_t, grad_in)},
           {DNNL_ARG_WEIGHTS, memory_of(plan->patches, patches)},
           {DNNL_ARG_DST, memory_of(plan->grad_weights, gw)}},
          {l.oc, l.rows(), l.patch(), true, false, false, l.bf16, "weight gradient"});
  *grad_weight = weight_gradient(gw, l);
  if (!l.input_grad) return {};
  auto gp = torch::empty({l.rows(), l.patch()});
  execute(*plan->bwd_data,
          {{DNNL_ARG_SRC, memory_of(plan->grad, grad_in)},
           {DNNL_ARG_WEIGHTS, memory_of(plan->weights, w)},
           {DNNL_ARG_DST, memory_of(plan->grad_patches, gp)}},
          {l.rows(), l.oc, l.patch(), false, false, false, l.bf16, "input gradient"});
  return col2im(gp, l);
}

std::vector<Layer> layers_of(c10::IntArrayRef x_sizes, bool bytes, bool bf16,
                             const std::vector<torch::Tensor>& params,
                             const std::vector<std::int64_t>& strides) {
  std::vector<Layer> layers;
  std::int64_t c = x_sizes[1], h = x_sizes[2], w = x_sizes[3];
  for (std::size_t i = 0; i < strides.size(); ++i) {
    const auto& weight = params[2 * i];
    TORCH_CHECK(weight.dim() == 4 && weight.size(1) == c && weight.size(2) == weight.size(3),
                "onednn_conv_encoder: weight ", i, " has shape ", weight.sizes(), " for ", c,
                " input channels");
    Layer l{x_sizes[0], c, weight.size(0), weight.size(2), strides[i], h, w, 0, 0, i > 0};
    l.bf16 = bf16;
    TORCH_CHECK(h >= l.k && w >= l.k && l.stride > 0, "onednn_conv_encoder: layer ", i,
                " has no output for a ", h, "x", w, " input");
    l.oh = (h - l.k) / l.stride + 1;
    l.ow = (w - l.k) / l.stride + 1;
    layers.push_back(l);
    c = l.oc;
    h = l.oh;
    w = l.ow;
  }
  layers[0].bytes = bytes;
  // From the top down: each layer computes only what the layer above reads, and that layer's
  // input is then exactly that crop.
  for (std::size_t i = layers.size() - 1; i > 0; --i) {
    Layer &above = layers[i], &below = layers[i - 1];
    below.oh = above.ih = (above.oh - 1) * above.stride + above.k;
    below.ow = above.iw = (above.ow - 1) * above.stride + above.k;
  }
  return layers;
}

// ReLU's backward in place (the gradient where the layer's output was positive, else 0) and the
// bias gradient (the column sums of the result) in one pass over the dense (rows, channels)
// tensors. The sums run in double: a float sum down 17,000 rows (the first layer at batch 32)
// drifts by 1e-4 of its size (the torch path's does), this one by about 1e-7.
PRIORLAB_VECTOR_CLONES
void relu_backward_and_sums(float* __restrict g, const float* __restrict y, std::int64_t rows,
                            std::int64_t cols, double* __restrict sums) {
  for (std::int64_t c = 0; c < cols; ++c) sums[c] = 0.0;
  for (std::int64_t r = 0; r < rows; ++r, g += cols, y += cols)
    for (std::int64_t c = 0; c < cols; ++c) {
      const float gc = g[c], v = y[c] > 0.0f ? gc : 0.0f;
      g[c] = v;
      sums[c] += static_cast<double>(v);
    }
}

// Masks `grad` (rows, oc) in place and returns the bias gradient.
torch::Tensor relu_backward_(torch::Tensor& grad, const torch::Tensor& output) {
  const std::int64_t rows = grad.size(0), cols = grad.size(1);
  std::vector<double> sums(static_cast<std::size_t>(cols));
  relu_backward_and_sums(grad.data_ptr<float>(), output.data_ptr<float>(), rows, cols, sums.data());
  auto bias = torch::empty({cols});
  for (std::int64_t c = 0; c < cols; ++c) bias.data_ptr<float>()[c] = static_cast<float>(sums[c]);
  return bias;
}

struct ConvEncoderFunction : public torch::autograd::Function<ConvEncoderFunction> {
  // params as a TensorList: that is how the autograd machinery sees each one as an input.
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& x,
                               at::TensorList param_list, const std::vector<std::int64_t>& strides,
                               bool bf16) {
    const std::vector<torch::Tensor> params = param_list.vec();
    const auto layers = layers_of(x.sizes(), x.scalar_type() == torch::kUInt8, bf16, params, strides);
    // Layer i's patch matrix, weight matrix and output (after the ReLU, NHWC).
    std::vector<torch::Tensor> patches, weights, outputs;
    for (std::size_t i = 0; i < layers.size(); ++i) {
      patches.push_back(i == 0 ? first_layer_patches(x, layers[0]) : im2col(outputs.back(), layers[i]));
      weights.push_back(weight_matrix(params[2 * i], layers[i]));
      outputs.push_back(
          forward_layer(layers[i], patches.back(), weights.back(), params[2 * i + 1].contiguous()));
    }
    const Layer& last = layers.back();
    const torch::Tensor act = outputs.back();
    ctx->save_for_backward(params);
    ctx->saved_data["outputs"] = outputs;
    ctx->saved_data["patches"] = patches;
    ctx->saved_data["weights"] = weights;
    ctx->saved_data["strides"] = strides;
    ctx->saved_data["x_sizes"] = x.sizes().vec();
    ctx->saved_data["x_bytes"] = layers[0].bytes;
    ctx->saved_data["bf16"] = bf16;
    return average_pool(act, last);
  }

  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grad_outputs) {
    const auto params = ctx->get_saved_variables();
    const auto outputs = ctx->saved_data["outputs"].toTensorVector();
    const auto patches = ctx->saved_data["patches"].toTensorVector();
    const auto weights = ctx->saved_data["weights"].toTensorVector();
    const auto strides = ctx->saved_data["strides"].toIntVector();
    const auto x_sizes = ctx->saved_data["x_sizes"].toIntVector();
    const auto layers = layers_of(x_sizes, ctx->saved_data["x_bytes"].toBool(),
                                  ctx->saved_data["bf16"].toBool(), params, strides);
    const Layer& last = layers.back();
    torch::Tensor grad = average_pool_backward(grad_outputs[0], last);
    torch::autograd::variable_list grads(params.size());
    for (std::size_t i = layers.size(); i-- > 0;) {
      const Layer& l = layers[i];
      torch::Tensor gw, gb = relu_backward_(grad, outputs[i]);
      auto grad_input = backward_layer(l, patches[i], weights[i], grad, &gw);
      grads[2 * i] = gw;
      grads[2 * i + 1] = gb;
      if (i > 0) grad = grad_input.view({layers[i - 1].rows(), layers[i - 1].oc});
    }
    torch::autograd::variable_list out{torch::Tensor()};
    out.insert(out.end(), grads.begin(), grads.end());
    out.push_back(torch::Tensor());  // strides
    out.push_back(torch::Tensor());  // bf16
    return out;
  }
};

}  // namespace

SharedFirstLayer::SharedFirstLayer() { ++sharing().scopes; }

SharedFirstLayer::~SharedFirstLayer() {
  if (--sharing().scopes == 0) sharing().entry = {};
}

std::int64_t SharedFirstLayer::hits() { return sharing().hits; }

bool rows_independent_of_batch() {
  // dnnl_cpu_isa_t values are bit sets of the ISA levels they include: avx512_core's bits are in
  // every later AVX-512 ISA and in no AVX2 one (avx2_vnni included).
  const unsigned isa = static_cast<unsigned>(dnnl_get_effective_cpu_isa());
  const unsigned avx512_core = static_cast<unsigned>(dnnl_cpu_isa_avx512_core);
  return (isa & avx512_core) == avx512_core;
}

bool vectorised_byte_patches() { return vectorised_byte_patches_setting(); }

void set_vectorised_byte_patches(bool on) { vectorised_byte_patches_setting() = on; }

EncoderBackend encoder_backend() { return backend_setting(); }

void set_encoder_backend(EncoderBackend backend) { backend_setting() = backend; }

const char* encoder_backend_name(EncoderBackend backend) {
  return backend == EncoderBackend::onednn ? "onednn" : "torch";
}

Precision parse_precision(const std::string& name, const std::string& what) {
  if (name == "fp32") return Precision::fp32;
  if (name == "bf16") return Precision::bf16;
  throw std::runtime_error(what + ": '" + name + "' is not one of fp32, bf16");
}

bool bf16_supported() {
  const auto isa = static_cast<unsigned>(dnnl::get_effective_cpu_isa());
  const auto bf16 = static_cast<unsigned>(dnnl::cpu_isa::avx512_core_bf16);
  return (isa & bf16) == bf16;
}

void require_bf16(const std::string& what) {
  if (!bf16_supported())
    throw std::runtime_error(what +
                             ": bf16 needs a CPU with AVX512_BF16 (oneDNN finds none on this one); use fp32");
  if (encoder_backend() != EncoderBackend::onednn)
    throw std::runtime_error(what +
                             ": bf16 needs the onednn encoder backend (PRIORLAB_ENCODER_BACKEND is torch)");
}

void require_bf16_encoders(const std::string& what, bool image, bool on_cpu) {
  if (!image)
    throw std::runtime_error(what +
                             " bf16: only image encoders have a bf16 path (these observations are vectors)");
  if (!on_cpu) throw std::runtime_error(what + " bf16: a CPU path only");
  require_bf16(what);
}

torch::Tensor onednn_conv_encoder(const torch::Tensor& x, const std::vector<torch::Tensor>& params,
                                  const std::vector<std::int64_t>& strides, Precision precision) {
  TORCH_CHECK(x.device().is_cpu() && (x.scalar_type() == torch::kFloat || x.scalar_type() == torch::kUInt8) &&
                  x.dim() == 4,
              "onednn_conv_encoder: needs a float or uint8 (N, C, H, W) CPU tensor");
  TORCH_CHECK(!x.requires_grad(), "onednn_conv_encoder: does not differentiate its input");
  TORCH_CHECK(params.size() == 2 * strides.size() && !strides.empty(),
              "onednn_conv_encoder: one (weight, bias) pair per stride");
  return ConvEncoderFunction::apply(x, at::TensorList(params), strides, precision == Precision::bf16);
}

}  // namespace priorlab::nn
