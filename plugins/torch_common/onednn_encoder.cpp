#include "onednn_encoder.h"

#include <cstdlib>
#include <cstring>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <tuple>

#include <oneapi/dnnl/dnnl.hpp>

namespace priorlab::nn {

namespace {

using tag = dnnl::memory::format_tag;
using dt = dnnl::memory::data_type;
using dims = dnnl::memory::dims;

EncoderBackend initial_backend() {
  const char* env = std::getenv("PRIORLAB_ENCODER_BACKEND");
  if (env == nullptr || *env == '\0' || std::strcmp(env, "onednn") == 0) return EncoderBackend::onednn;
  if (std::strcmp(env, "torch") == 0) return EncoderBackend::torch;
  throw std::runtime_error(std::string("PRIORLAB_ENCODER_BACKEND: '") + env + "' is not one of torch, onednn");
}

EncoderBackend& backend_setting() {
  static EncoderBackend backend = initial_backend();
  return backend;
}

dnnl::engine& cpu_engine() {
  static dnnl::engine engine(dnnl::engine::kind::cpu, 0);
  return engine;
}

dnnl::stream& cpu_stream() {
  thread_local dnnl::stream stream(cpu_engine());
  return stream;
}

// One layer's geometry. Activations are NHWC, i.e. a row-major (n * oh * ow, channels) matrix.
struct Layer {
  std::int64_t n, ic, oc, k, stride, ih, iw, oh, ow;
  bool input_grad;  // the layer below needs d/d(input): false for the first layer
  std::int64_t rows() const { return n * oh * ow; }
  std::int64_t patch() const { return k * k * ic; }
  auto key() const { return std::make_tuple(n, ic, oc, k, stride, ih, iw, input_grad); }
};

// A conv kernel is slow at a tiny output (the last layer: 2x2 from 5x5; measured 0.8 ms forward
// and 1.7 ms backward against 0.4 and 0.8 ms for the same arithmetic as im2col + matmul, batch 32,
// one thread); im2col of a layer that small costs next to nothing.
bool as_matmul(const Layer& l) { return l.oh * l.ow <= 4; }

dnnl::memory::desc nhwc(std::int64_t n, std::int64_t c, std::int64_t h, std::int64_t w) {
  return dnnl::memory::desc({n, c, h, w}, dt::f32, tag::nhwc);
}

dnnl::memory memory_of(const dnnl::memory::desc& md, const torch::Tensor& t) {
  return dnnl::memory(md, cpu_engine(), t.data_ptr());
}

torch::Tensor buffer_for(const dnnl::memory::desc& md) {
  return torch::empty({static_cast<std::int64_t>(md.get_size() / sizeof(float))});
}

dnnl::primitive_attr relu_attr() {
  dnnl::post_ops ops;
  ops.append_eltwise(1.0f, dnnl::algorithm::eltwise_relu, 0.0f, 0.0f);
  dnnl::primitive_attr attr;
  attr.set_post_ops(ops);
  return attr;
}

// A weight in the layout a primitive wants: the torch tensor itself when the layouts agree.
struct WeightView {
  torch::Tensor storage;
  dnnl::memory memory;
};

WeightView reordered(const torch::Tensor& weight, const dnnl::memory::desc& user, const dnnl::memory::desc& wanted) {
  dnnl::memory src = memory_of(user, weight);
  if (wanted == user) return {weight, src};
  WeightView out{buffer_for(wanted), {}};
  out.memory = memory_of(wanted, out.storage);
  dnnl::reorder(src, out.memory).execute(cpu_stream(), src, out.memory);
  return out;
}

// oneDNN convolution primitives for a layer, NHWC in and out, created once per geometry.
struct ConvPlan {
  explicit ConvPlan(const Layer& l) : layer(l) {
    const dims strides{l.stride, l.stride}, pad{0, 0};
    src = nhwc(l.n, l.ic, l.ih, l.iw);
    dst = nhwc(l.n, l.oc, l.oh, l.ow);
    user_weights = dnnl::memory::desc({l.oc, l.ic, l.k, l.k}, dt::f32, tag::oihw);
    bias = dnnl::memory::desc({l.oc}, dt::f32, tag::x);
    const dnnl::memory::desc any_weights({l.oc, l.ic, l.k, l.k}, dt::f32, tag::any);
    fwd_pd = dnnl::convolution_forward::primitive_desc(
        dnnl::convolution_forward::desc(dnnl::prop_kind::forward_training, dnnl::algorithm::convolution_direct, src,
                                        any_weights, bias, dst, strides, pad, pad),
        relu_attr(), cpu_engine());
    fwd = dnnl::convolution_forward(fwd_pd);
  }
  void make_backward() {
    if (bwd_weights) return;
    const Layer& l = layer;
    const dims strides{l.stride, l.stride}, pad{0, 0};
    const dnnl::memory::desc any_weights({l.oc, l.ic, l.k, l.k}, dt::f32, tag::any);
    bwd_weights_pd = dnnl::convolution_backward_weights::primitive_desc(
        dnnl::convolution_backward_weights::desc(dnnl::algorithm::convolution_direct, src, any_weights, bias, dst,
                                                 strides, pad, pad),
        cpu_engine(), fwd_pd);
    if (l.input_grad) {
      bwd_data_pd = dnnl::convolution_backward_data::primitive_desc(
          dnnl::convolution_backward_data::desc(dnnl::algorithm::convolution_direct, src, any_weights, dst, strides,
                                                pad, pad),
          cpu_engine(), fwd_pd);
      bwd_data = dnnl::convolution_backward_data(*bwd_data_pd);
    }
    bwd_weights = dnnl::convolution_backward_weights(*bwd_weights_pd);
  }
  Layer layer;
  dnnl::memory::desc src, dst, user_weights, bias;
  dnnl::convolution_forward::primitive_desc fwd_pd;
  dnnl::convolution_forward fwd;
  std::optional<dnnl::convolution_backward_weights::primitive_desc> bwd_weights_pd;
  std::optional<dnnl::convolution_backward_weights> bwd_weights;
  std::optional<dnnl::convolution_backward_data::primitive_desc> bwd_data_pd;
  std::optional<dnnl::convolution_backward_data> bwd_data;
};

// The same layer as im2col + matmul: patches P (rows, ic*k*k) with columns ordered (c, kh, kw),
// weights W (oc, ic*k*k) in that order, i.e. the OIHW tensor itself. Forward Y = relu(P W^T + b); backward dW = dY^T P,
// dP = dY W.
struct MatmulPlan {
  explicit MatmulPlan(const Layer& l) : layer(l) {
    const std::int64_t m = l.rows(), kd = l.patch(), oc = l.oc;
    patches = dnnl::memory::desc({m, kd}, dt::f32, tag::ab);
    weights_t = dnnl::memory::desc({kd, oc}, dt::f32, dims{1, kd});  // W seen transposed
    bias = dnnl::memory::desc({1, oc}, dt::f32, tag::ab);
    out = dnnl::memory::desc({m, oc}, dt::f32, tag::ab);
    fwd = dnnl::matmul(dnnl::matmul::primitive_desc(dnnl::matmul::desc(patches, weights_t, bias, out), relu_attr(),
                                                    cpu_engine()));
  }
  void make_backward() {
    if (bwd_weights) return;
    const Layer& l = layer;
    const std::int64_t m = l.rows(), kd = l.patch(), oc = l.oc;
    grad_t = dnnl::memory::desc({oc, m}, dt::f32, dims{1, oc});  // dY seen transposed
    grad = dnnl::memory::desc({m, oc}, dt::f32, tag::ab);
    weights = dnnl::memory::desc({oc, kd}, dt::f32, tag::ab);
    grad_weights = dnnl::memory::desc({oc, kd}, dt::f32, tag::ab);
    bwd_weights = dnnl::matmul(dnnl::matmul::primitive_desc(dnnl::matmul::desc(grad_t, patches, grad_weights),
                                                            cpu_engine()));
    if (l.input_grad)
      bwd_data = dnnl::matmul(dnnl::matmul::primitive_desc(dnnl::matmul::desc(grad, weights, patches), cpu_engine()));
  }
  Layer layer;
  dnnl::memory::desc patches, weights_t, bias, out, grad_t, grad, weights, grad_weights;
  dnnl::matmul fwd;
  std::optional<dnnl::matmul> bwd_weights, bwd_data;
};

struct Plans {
  std::mutex mutex;
  std::map<decltype(std::declval<Layer>().key()), std::shared_ptr<ConvPlan>> conv;
  std::map<decltype(std::declval<Layer>().key()), std::shared_ptr<MatmulPlan>> matmul;
};

Plans& plans() {
  static Plans p;
  return p;
}

template <class Plan>
std::shared_ptr<Plan> plan_for(std::map<decltype(std::declval<Layer>().key()), std::shared_ptr<Plan>>& cache,
                               const Layer& l, bool backward) {
  std::lock_guard<std::mutex> lock(plans().mutex);
  auto& slot = cache[l.key()];
  if (!slot) slot = std::make_shared<Plan>(l);
  if (backward) slot->make_backward();
  return slot;
}

// Every (patch row, kh, kw) of a layer: f(patch, pixel) gets the offset of channel 0's entry in
// the patch matrix (channel c at + c * k * k: columns are in the weights' own (c, kh, kw) order)
// and of the input pixel's channel 0 in the NHWC activation (channel c at + c).
template <class F>
void for_each_window(const Layer& l, F f) {
  std::int64_t patch = 0;
  for (std::int64_t n = 0; n < l.n; ++n)
    for (std::int64_t oy = 0; oy < l.oh; ++oy)
      for (std::int64_t ox = 0; ox < l.ow; ++ox, patch += l.patch())
        for (std::int64_t kh = 0; kh < l.k; ++kh)
          for (std::int64_t kw = 0; kw < l.k; ++kw)
            f(patch + kh * l.k + kw, ((n * l.ih + oy * l.stride + kh) * l.iw + ox * l.stride + kw) * l.ic);
}

// im2col, in the weights' order so the OIHW weight is the matmul's operand as it is (a permuted
// copy of the weight cost more than the patches, which are half its size at batch 32).
torch::Tensor im2col(const torch::Tensor& act, const Layer& l) {
  auto patches = torch::empty({l.rows(), l.patch()});
  const float* a = act.data_ptr<float>();
  float* p = patches.data_ptr<float>();
  const std::int64_t kk = l.k * l.k;
  for_each_window(l, [&](std::int64_t at, std::int64_t pixel) {
    for (std::int64_t c = 0; c < l.ic; ++c) p[at + c * kk] = a[pixel + c];
  });
  return patches;
}

// col2im: every patch entry adds into the input pixel it was read from (pixels overlap when the
// stride is below the kernel size).
torch::Tensor col2im(const torch::Tensor& grad_patches, const Layer& l) {
  auto grad = torch::zeros({l.n, l.ih, l.iw, l.ic});
  const float* p = grad_patches.data_ptr<float>();
  float* g = grad.data_ptr<float>();
  const std::int64_t kk = l.k * l.k;
  for_each_window(l, [&](std::int64_t at, std::int64_t pixel) {
    for (std::int64_t c = 0; c < l.ic; ++c) g[pixel + c] += p[at + c * kk];
  });
  return grad;
}

torch::Tensor forward_layer(const Layer& l, const torch::Tensor& input, const torch::Tensor& weight,
                            const torch::Tensor& bias, torch::Tensor* patches_out) {
  auto out = torch::empty({l.rows(), l.oc});
  auto& stream = cpu_stream();
  if (as_matmul(l)) {
    auto plan = plan_for(plans().matmul, l, false);
    auto patches = im2col(input, l);
    auto w = weight.view({l.oc, l.patch()});
    plan->fwd.execute(stream, {{DNNL_ARG_SRC, memory_of(plan->patches, patches)},
                               {DNNL_ARG_WEIGHTS, memory_of(plan->weights_t, w)},
                               {DNNL_ARG_BIAS, memory_of(plan->bias, bias)},
                               {DNNL_ARG_DST, memory_of(plan->out, out)}});
    *patches_out = patches;
  } else {
    auto plan = plan_for(plans().conv, l, false);
    WeightView w = reordered(weight, plan->user_weights, plan->fwd_pd.weights_desc());
    plan->fwd.execute(stream, {{DNNL_ARG_SRC, memory_of(plan->src, input)},
                               {DNNL_ARG_WEIGHTS, w.memory},
                               {DNNL_ARG_BIAS, memory_of(plan->bias, bias)},
                               {DNNL_ARG_DST, memory_of(plan->dst, out)}});
  }
  return out;
}

// grad: d/d(output) after the ReLU mask, (rows, oc). Writes the weight and bias gradients;
// returns d/d(input) as an NHWC (n, ih, iw, ic) tensor when the layer has an input gradient.
torch::Tensor backward_layer(const Layer& l, const torch::Tensor& input, const torch::Tensor& patches,
                             const torch::Tensor& weight, const torch::Tensor& grad, torch::Tensor* grad_weight,
                             torch::Tensor* grad_bias) {
  auto& stream = cpu_stream();
  torch::Tensor grad_input;
  if (as_matmul(l)) {
    *grad_bias = grad.sum(0);
    auto plan = plan_for(plans().matmul, l, true);
    auto gw = torch::empty({l.oc, l.patch()});
    plan->bwd_weights->execute(stream, {{DNNL_ARG_SRC, memory_of(plan->grad_t, grad)},
                                        {DNNL_ARG_WEIGHTS, memory_of(plan->patches, patches)},
                                        {DNNL_ARG_DST, memory_of(plan->grad_weights, gw)}});
    *grad_weight = gw.view({l.oc, l.ic, l.k, l.k});
    if (l.input_grad) {
      auto w = weight.view({l.oc, l.patch()});
      auto gp = torch::empty({l.rows(), l.patch()});
      plan->bwd_data->execute(stream, {{DNNL_ARG_SRC, memory_of(plan->grad, grad)},
                                       {DNNL_ARG_WEIGHTS, memory_of(plan->weights, w)},
                                       {DNNL_ARG_DST, memory_of(plan->patches, gp)}});
      grad_input = col2im(gp, l);
    }
  } else {
    auto plan = plan_for(plans().conv, l, true);
    const auto wanted = plan->bwd_weights_pd->diff_weights_desc();
    *grad_weight = torch::empty({l.oc, l.ic, l.k, l.k});
    *grad_bias = torch::empty({l.oc});
    torch::Tensor gw_buffer = wanted == plan->user_weights ? *grad_weight : buffer_for(wanted);
    dnnl::memory gw = memory_of(wanted, gw_buffer);
    plan->bwd_weights->execute(stream, {{DNNL_ARG_SRC, memory_of(plan->src, input)},
                                        {DNNL_ARG_DIFF_DST, memory_of(plan->dst, grad)},
                                        {DNNL_ARG_DIFF_WEIGHTS, gw},
                                        {DNNL_ARG_DIFF_BIAS, memory_of(plan->bias, *grad_bias)}});
    if (!(wanted == plan->user_weights)) {
      dnnl::memory user = memory_of(plan->user_weights, *grad_weight);
      dnnl::reorder(gw, user).execute(stream, gw, user);
    }
    if (l.input_grad) {
      WeightView w = reordered(weight, plan->user_weights, plan->bwd_data_pd->weights_desc());
      grad_input = torch::empty({l.n, l.ih, l.iw, l.ic});
      plan->bwd_data->execute(stream, {{DNNL_ARG_DIFF_DST, memory_of(plan->dst, grad)},
                                       {DNNL_ARG_WEIGHTS, w.memory},
                                       {DNNL_ARG_DIFF_SRC, memory_of(plan->src, grad_input)}});
    }
  }
  return grad_input;
}

std::vector<Layer> layers_of(c10::IntArrayRef x_sizes, const std::vector<torch::Tensor>& params,
                             const std::vector<std::int64_t>& strides) {
  std::vector<Layer> layers;
  std::int64_t c = x_sizes[1], h = x_sizes[2], w = x_sizes[3];
  for (std::size_t i = 0; i < strides.size(); ++i) {
    const auto& weight = params[2 * i];
    TORCH_CHECK(weight.dim() == 4 && weight.size(1) == c && weight.size(2) == weight.size(3),
                "onednn_conv_encoder: weight ", i, " has shape ", weight.sizes(), " for ", c, " input channels");
    Layer l{x_sizes[0], c, weight.size(0), weight.size(2), strides[i], h, w, 0, 0, i > 0};
    TORCH_CHECK(h >= l.k && w >= l.k && l.stride > 0, "onednn_conv_encoder: layer ", i, " has no output for a ", h, "x",
                w, " input");
    l.oh = (h - l.k) / l.stride + 1;
    l.ow = (w - l.k) / l.stride + 1;
    layers.push_back(l);
    c = l.oc;
    h = l.oh;
    w = l.ow;
  }
  return layers;
}

// ReLU's backward in place: the gradient where the layer's output was positive, else 0. Both are
// dense (rows, channels) tensors this function owns; torch::threshold_backward made a new tensor
// and was a tenth of the encoder's backward.
void relu_backward_(torch::Tensor& grad, const torch::Tensor& output) {
  float* g = grad.data_ptr<float>();
  const float* y = output.data_ptr<float>();
  const std::int64_t n = grad.numel();
  for (std::int64_t i = 0; i < n; ++i) g[i] = y[i] > 0.0f ? g[i] : 0.0f;
}

struct ConvEncoderFunction : public torch::autograd::Function<ConvEncoderFunction> {
  // params as a TensorList: that is how the autograd machinery sees each one as an input.
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& x, at::TensorList param_list,
                               const std::vector<std::int64_t>& strides) {
    const std::vector<torch::Tensor> params = param_list.vec();
    const auto layers = layers_of(x.sizes(), params, strides);
    // NHWC: a channels-last tensor already is; anything else is copied once. inputs[i] is layer
    // i's input, inputs[i + 1] its output (after the ReLU); patches[i] its im2col matrix (matmul
    // layers) or an empty tensor.
    std::vector<torch::Tensor> inputs{x.contiguous(at::MemoryFormat::ChannelsLast)}, patches;
    for (std::size_t i = 0; i < layers.size(); ++i) {
      torch::Tensor p;
      auto w = params[2 * i].contiguous(), b = params[2 * i + 1].contiguous();
      inputs.push_back(forward_layer(layers[i], inputs.back(), w, b, &p));
      patches.push_back(p.defined() ? p : torch::empty({0}));
    }
    const Layer& last = layers.back();
    const torch::Tensor act = inputs.back();
    ctx->save_for_backward(params);
    ctx->saved_data["inputs"] = inputs;
    ctx->saved_data["patches"] = patches;
    ctx->saved_data["strides"] = strides;
    ctx->saved_data["x_sizes"] = x.sizes().vec();
    return act.view({last.n, last.oh * last.ow, last.oc}).mean(1);
  }

  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grad_outputs) {
    const auto params = ctx->get_saved_variables();
    const auto inputs = ctx->saved_data["inputs"].toTensorVector();
    const auto patches = ctx->saved_data["patches"].toTensorVector();
    const auto strides = ctx->saved_data["strides"].toIntVector();
    const auto x_sizes = ctx->saved_data["x_sizes"].toIntVector();
    const auto layers = layers_of(x_sizes, params, strides);
    const Layer& last = layers.back();
    // Global average pooling spreads each feature's gradient evenly over the last map.
    torch::Tensor grad = (grad_outputs[0].contiguous() / static_cast<double>(last.oh * last.ow))
                             .unsqueeze(1)
                             .expand({last.n, last.oh * last.ow, last.oc})
                             .contiguous()
                             .view({last.rows(), last.oc});
    torch::autograd::variable_list grads(params.size());
    for (std::size_t i = layers.size(); i-- > 0;) {
      const Layer& l = layers[i];
      relu_backward_(grad, inputs[i + 1]);
      torch::Tensor gw, gb;
      auto grad_input = backward_layer(l, inputs[i], patches[i], params[2 * i].contiguous(), grad, &gw, &gb);
      grads[2 * i] = gw;
      grads[2 * i + 1] = gb;
      if (i > 0) grad = grad_input.view({layers[i - 1].rows(), layers[i - 1].oc});
    }
    torch::autograd::variable_list out{torch::Tensor()};
    out.insert(out.end(), grads.begin(), grads.end());
    out.push_back(torch::Tensor());  // strides
    return out;
  }
};

}  // namespace

EncoderBackend encoder_backend() { return backend_setting(); }

void set_encoder_backend(EncoderBackend backend) { backend_setting() = backend; }

const char* encoder_backend_name(EncoderBackend backend) {
  return backend == EncoderBackend::onednn ? "onednn" : "torch";
}

torch::Tensor onednn_conv_encoder(const torch::Tensor& x, const std::vector<torch::Tensor>& params,
                                  const std::vector<std::int64_t>& strides) {
  TORCH_CHECK(x.device().is_cpu() && x.scalar_type() == torch::kFloat && x.dim() == 4,
              "onednn_conv_encoder: needs a float (N, C, H, W) CPU tensor");
  TORCH_CHECK(!x.requires_grad(), "onednn_conv_encoder: does not differentiate its input");
  TORCH_CHECK(params.size() == 2 * strides.size() && !strides.empty(),
              "onednn_conv_encoder: one (weight, bias) pair per stride");
  return ConvEncoderFunction::apply(x, at::TensorList(params), strides);
}

}  // namespace priorlab::nn
