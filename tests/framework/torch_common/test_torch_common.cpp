// The shared networks and Gaussian algebra against hand computation and Monte Carlo.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <sstream>

#include <nlohmann/json.hpp>

#include "priorlab/torch/fused_adam.h"
#include "priorlab/torch/gaussian.h"
#include "priorlab/torch/networks.h"
#include "priorlab/torch/observations.h"
#include "priorlab/torch/onednn_encoder.h"
#include "priorlab/torch/threads.h"

using namespace priorlab;
using namespace priorlab::nn;

TEST(Gaussian, LogProbAndEntropyByHand) {
  configure_threads(1);
  auto x = torch::tensor({{0.5, -1.0}});
  auto m = torch::tensor({{0.0, 0.0}});
  auto s = torch::tensor({{1.0, 2.0}});
  // log N(0.5; 0, 1) + log N(-1; 0, 2) = (-0.125 - 0.9189385) + (-0.125 - log 2 - 0.9189385)
  double expected = -0.125 - 0.5 * std::log(2 * M_PI) + (-0.125 - std::log(2.0) - 0.5 * std::log(2 * M_PI));
  EXPECT_NEAR(gaussian_log_prob(x, m, s).item<double>(), expected, 1e-5);
  EXPECT_NEAR(gaussian_entropy(s).item<double>(), std::log(2.0) + (1 + std::log(2 * M_PI)), 1e-5);
}

TEST(Gaussian, KlByHandAndAgainstMonteCarlo) {
  auto m1 = torch::tensor({{0.3, -0.2}}), s1 = torch::tensor({{0.5, 0.8}});
  auto m2 = torch::tensor({{0.0, 0.1}}), s2 = torch::tensor({{0.4, 1.0}});
  double hand = 0;
  double a[2][4] = {{0.3, 0.5, 0.0, 0.4}, {-0.2, 0.8, 0.1, 1.0}};
  for (auto& d : a)
    hand += std::log(d[3] / d[1]) + (d[1] * d[1] + (d[0] - d[2]) * (d[0] - d[2])) / (2 * d[3] * d[3]) - 0.5;
  double kl = gaussian_kl(m1, s1, m2, s2).item<double>();
  EXPECT_NEAR(kl, hand, 1e-5);
  torch::manual_seed(0);
  const int n = 400000;
  auto x = m1 + s1 * torch::randn({n, 2});
  double mc = (gaussian_log_prob(x, m1.expand({n, 2}), s1.expand({n, 2})) -
               gaussian_log_prob(x, m2.expand({n, 2}), s2.expand({n, 2})))
                  .mean()
                  .item<double>();
  EXPECT_NEAR(mc, kl, 0.01);
  EXPECT_NEAR(gaussian_kl(m1, s1, m1, s1).item<double>(), 0.0, 1e-7);
}

TEST(Gaussian, TanhCorrectionIsTheChangeOfVariables) {
  // For a = tanh(u), p(a) = p(u) / |da/du| = p(u) / (1 - tanh(u)^2).
  auto u = torch::tensor({{0.7}});
  auto m = torch::tensor({{0.2}}), s = torch::tensor({{0.6}});
  double by_hand = gaussian_log_prob(u, m, s).item<double>() - std::log(1 - std::tanh(0.7) * std::tanh(0.7));
  EXPECT_NEAR(tanh_log_prob(u, m, s, 0.0).item<double>(), by_hand, 1e-6);
  EXPECT_NEAR(tanh_log_prob(u, m, s).item<double>(), by_hand, 1e-4);  // eps 1e-6 barely moves it
}

TEST(Gaussian, NllAsInTheReferenceCode) {
  auto m = torch::tensor({{0.0, 1.0}}), s = torch::tensor({{1.0, 0.5}}), y = torch::tensor({{1.0, 1.0}});
  double v1 = 1.0 + 1e-6, v2 = 0.25 + 1e-6;
  double expected = 0.5 * ((std::log(v1) + 1.0 / v1) + (std::log(v2) + 0.0)) / 2.0;
  EXPECT_NEAR(gaussian_nll(m, s, y).item<double>(), expected, 1e-6);
}

TEST(Networks, ShapesOfThePaperNetworks) {
  torch::manual_seed(1);
  EnvSpec spec;
  spec.obs_shape = {80, 80, 9};
  spec.obs_dtype = DType::uint8;
  ObsLayout layout = layout_of(spec);
  std::vector<std::uint8_t> frames(2 * 80 * 80 * 9, 128);
  auto x = observations_to_tensor(layout, frames.data(), 2);
  EXPECT_EQ(x.sizes(), (std::vector<std::int64_t>{2, 9, 80, 80}));
  EXPECT_EQ(x.scalar_type(), torch::kUInt8);  // the encoders read it as x / 255
  EXPECT_EQ(x.max().item<int>(), 128);
  GaussianPolicy plain(layout, 2, false), squashed(layout, 2, true);
  auto out = plain->forward(x);
  EXPECT_EQ(out.mean.sizes(), (std::vector<std::int64_t>{2, 2}));
  EXPECT_TRUE((out.std > 0).all().item<bool>());
  auto sq = squashed->forward(x);
  EXPECT_TRUE((sq.log_std >= -20).all().item<bool>() && (sq.log_std <= 2).all().item<bool>());
  QNetwork q(layout, 2);
  EXPECT_EQ(q->forward(x, torch::zeros({2, 2})).sizes(), (std::vector<std::int64_t>{2}));
  VNetwork v(layout);
  EXPECT_EQ(v->forward(x).sizes(), (std::vector<std::int64_t>{2}));
  // Parameter count of the conv encoder: 9*16*9+16 + 16*64*9+64 + 64*128*9+128 + 128*256*9+256
  std::int64_t conv = 9 * 16 * 9 + 16 + 16 * 64 * 9 + 64 + 64 * 128 * 9 + 128 + 128 * 256 * 9 + 256;
  std::int64_t params = 0;
  for (const auto& p : Encoder(layout)->parameters()) params += p.numel();
  EXPECT_EQ(params, conv);
}

TEST(Networks, PolyakBlendsTowardsTheSource) {
  EnvSpec spec;
  spec.obs_shape = {3};
  ObsLayout layout = layout_of(spec);
  torch::manual_seed(2);
  VNetwork a(layout), b(layout);
  auto before = b->parameters()[0].clone();
  polyak_update(*b, *a, 0.25);
  auto expected = 0.75 * before + 0.25 * a->parameters()[0];
  EXPECT_TRUE(torch::allclose(b->parameters()[0], expected));
  polyak_update(*b, *a, 1.0);
  EXPECT_TRUE(torch::equal(b->parameters()[0], a->parameters()[0]));
}

namespace {

// Features and every parameter gradient of one encoder under one backend, for a fixed weighted
// sum of the features (so each feature's gradient differs).
struct EncoderResult {
  torch::Tensor features;
  std::vector<torch::Tensor> grads;
};

EncoderResult run_encoder(Encoder& encoder, const torch::Tensor& x, EncoderBackend backend) {
  set_encoder_backend(backend);
  for (auto& p : encoder->parameters()) p.mutable_grad() = torch::Tensor();
  auto f = encoder->forward(x);
  auto weights = torch::linspace(-1.0, 1.0, f.numel()).view(f.sizes());
  (f * weights).sum().backward();
  EncoderResult r{f.detach().clone(), {}};
  for (auto& p : encoder->parameters()) r.grads.push_back(p.grad().clone());
  set_encoder_backend(EncoderBackend::onednn);
  return r;
}

ObsLayout image_layout() {
  EnvSpec spec;
  spec.obs_shape = {80, 80, 9};
  spec.obs_dtype = DType::uint8;
  return layout_of(spec);
}

}  // namespace

TEST(OneDnnEncoder, AgreesWithTheTorchPathInFeaturesAndEveryGradient) {
  configure_threads(1);
  torch::manual_seed(3);
  Encoder encoder(image_layout());
  for (std::int64_t n : {1, 5, 32}) {
    // Channels-last (as the replay and observations_to_tensor make it) and plain NCHW input.
    for (bool channels_last : {true, false}) {
      auto x = torch::rand({n, 9, 80, 80});
      if (channels_last) x = x.contiguous(at::MemoryFormat::ChannelsLast);
      // The reference is the torch path in double precision: the float torch path itself is off
      // by up to 1e-4 of a gradient's size at batch 32 (a float sum over 17,000 positions), ours
      // by about 1e-5.
      encoder->to(torch::kDouble);
      auto ref = run_encoder(encoder, x.to(torch::kDouble), EncoderBackend::torch);
      encoder->to(torch::kFloat);
      auto ours = run_encoder(encoder, x, EncoderBackend::onednn);
      SCOPED_TRACE("batch " + std::to_string(n) + (channels_last ? " channels-last" : " NCHW"));
      EXPECT_GT(ref.features.abs().max().item<double>(), 1e-3);  // not all ReLUs dead
      EXPECT_LT((ours.features.to(torch::kDouble) - ref.features).abs().max().item<double>(),
                2e-5 * ref.features.abs().max().item<double>());
      ASSERT_EQ(ours.grads.size(), 8u);
      for (std::size_t i = 0; i < ref.grads.size(); ++i) {
        const double scale = ref.grads[i].abs().max().item<double>();
        EXPECT_GT(scale, 0.0) << "parameter " << i;
        EXPECT_LT((ours.grads[i].to(torch::kDouble) - ref.grads[i]).abs().max().item<double>(), 5e-5 * scale)
            << "parameter " << i;
      }
    }
  }
}

// The replay hands the encoders its uint8 NCHW bytes: read as value / 255, the same as the
// float observation would be.
TEST(OneDnnEncoder, ReadsUint8BatchesAsValueOver255) {
  configure_threads(1);
  torch::manual_seed(7);
  Encoder encoder(image_layout());
  for (std::int64_t n : {1, 32}) {
    auto bytes = torch::randint(0, 256, {n, 9, 80, 80}, torch::TensorOptions().dtype(torch::kUInt8));
    auto unit = bytes.to(torch::kFloat) / 255.0;
    SCOPED_TRACE("batch " + std::to_string(n));
    // The torch path converts: exactly the float input's result.
    auto torch_bytes = run_encoder(encoder, bytes, EncoderBackend::torch);
    auto torch_unit = run_encoder(encoder, unit, EncoderBackend::torch);
    EXPECT_TRUE(torch::equal(torch_bytes.features, torch_unit.features));
    for (std::size_t i = 0; i < torch_unit.grads.size(); ++i)
      EXPECT_TRUE(torch::equal(torch_bytes.grads[i], torch_unit.grads[i])) << "parameter " << i;
    // oneDNN reads the bytes itself: against the double-precision reference as above.
    encoder->to(torch::kDouble);
    auto ref = run_encoder(encoder, unit.to(torch::kDouble), EncoderBackend::torch);
    encoder->to(torch::kFloat);
    auto ours = run_encoder(encoder, bytes, EncoderBackend::onednn);
    EXPECT_LT((ours.features.to(torch::kDouble) - ref.features).abs().max().item<double>(),
              2e-5 * ref.features.abs().max().item<double>());
    for (std::size_t i = 0; i < ref.grads.size(); ++i)
      EXPECT_LT((ours.grads[i].to(torch::kDouble) - ref.grads[i]).abs().max().item<double>(),
                5e-5 * ref.grads[i].abs().max().item<double>())
          << "parameter " << i;
  }
}

// Demonstrations and environment observations are HWC bytes: observations_to_tensor hands them
// over in channels-last memory (copied, not transposed). Both backends must give exactly the
// bits of the same bytes in NCHW, so that a prior's fit and an agent's act are unchanged by it.
TEST(OneDnnEncoder, ChannelsLastBytesGiveExactlyTheNchwResult) {
  configure_threads(1);
  torch::manual_seed(8);
  Encoder encoder(image_layout());
  for (std::int64_t n : {1, 5, 32}) {
    auto hwc = torch::randint(0, 256, {n, 80, 80, 9}, torch::TensorOptions().dtype(torch::kUInt8));
    ObsLayout layout = image_layout();
    auto channels_last = observations_to_tensor(layout, hwc.data_ptr(), n);
    EXPECT_TRUE(channels_last.is_contiguous(at::MemoryFormat::ChannelsLast));
    EXPECT_NE(channels_last.data_ptr(), hwc.data_ptr());  // a copy: the caller's buffer may go away
    auto nchw = channels_last.contiguous();
    ASSERT_TRUE(torch::equal(nchw, hwc.permute({0, 3, 1, 2})));
    SCOPED_TRACE("batch " + std::to_string(n));
    for (EncoderBackend backend : {EncoderBackend::onednn, EncoderBackend::torch}) {
      auto a = run_encoder(encoder, channels_last, backend), b = run_encoder(encoder, nchw, backend);
      EXPECT_TRUE(torch::equal(a.features, b.features)) << encoder_backend_name(backend);
      for (std::size_t i = 0; i < a.grads.size(); ++i)
        EXPECT_TRUE(torch::equal(a.grads[i], b.grads[i]))
            << encoder_backend_name(backend) << " parameter " << i;
    }
  }
}

// The AVX-512 kernels for the first layer's patches from bytes (where this CPU has them) give
// the scalar loops' bits exactly, NCHW and channels-last, fp32 and bf16, for the paper's 9
// channels and for 3 (one frame: a single register gather in NCHW).
TEST(OneDnnEncoder, VectorisedBytePatchesGiveTheScalarLoopsBits) {
  configure_threads(1);
  torch::manual_seed(13);
  for (std::int64_t channels : {9, 3}) {
    EnvSpec spec;
    spec.obs_shape = {80, 80, channels};
    spec.obs_dtype = DType::uint8;
    Encoder encoder(layout_of(spec));
    auto bytes = torch::randint(0, 256, {32, channels, 80, 80}, torch::TensorOptions().dtype(torch::kUInt8));
    for (Precision precision : {Precision::fp32, Precision::bf16}) {
      if (precision == Precision::bf16 && !bf16_supported()) continue;
      set_encoder_precision(*encoder, precision);
      for (bool channels_last : {false, true}) {
        SCOPED_TRACE(std::to_string(channels) + " channels, " +
                     (precision == Precision::bf16 ? "bf16" : "fp32") +
                     (channels_last ? ", channels-last" : ", NCHW"));
        auto x = channels_last ? bytes.contiguous(at::MemoryFormat::ChannelsLast) : bytes;
        set_vectorised_byte_patches(false);
        auto scalar = run_encoder(encoder, x, EncoderBackend::onednn);
        set_vectorised_byte_patches(true);
        auto vectorised = run_encoder(encoder, x, EncoderBackend::onednn);
        EXPECT_TRUE(torch::equal(scalar.features, vectorised.features));
        for (std::size_t i = 0; i < scalar.grads.size(); ++i)
          EXPECT_TRUE(torch::equal(scalar.grads[i], vectorised.grads[i])) << "parameter " << i;
      }
    }
  }
}

TEST(OneDnnEncoder, IsDeterministicAndWorksWithoutGradients) {
  configure_threads(1);
  torch::manual_seed(4);
  Encoder encoder(image_layout());
  auto x = torch::rand({7, 9, 80, 80}).contiguous(at::MemoryFormat::ChannelsLast);
  auto a = run_encoder(encoder, x, EncoderBackend::onednn),
       b = run_encoder(encoder, x, EncoderBackend::onednn);
  EXPECT_TRUE(torch::equal(a.features, b.features));
  for (std::size_t i = 0; i < a.grads.size(); ++i) EXPECT_TRUE(torch::equal(a.grads[i], b.grads[i])) << i;
  torch::NoGradGuard no_grad;
  EXPECT_TRUE(torch::equal(encoder->forward(x), a.features));
}

// The first layer's patches are shared only inside a SharedFirstLayer scope, only for the same
// unchanged tensor; outside a scope a write through data_ptr() (as the replay's gather does it,
// unseen by the version counter) must show in the next forward.
TEST(OneDnnEncoder, SharesFirstLayerPatchesOnlyInAScopeAndForTheSameUnchangedInput) {
  configure_threads(1);
  torch::manual_seed(6);
  Encoder encoder(image_layout());
  torch::NoGradGuard no_grad;
  auto x = torch::rand({3, 9, 80, 80}).contiguous(at::MemoryFormat::ChannelsLast);
  auto first = encoder->forward(x);
  {
    SharedFirstLayer scope;
    const auto hits = SharedFirstLayer::hits();
    EXPECT_TRUE(torch::equal(encoder->forward(x), first));
    EXPECT_TRUE(torch::equal(encoder->forward(x), first));
    EXPECT_EQ(SharedFirstLayer::hits(), hits + 1);  // the second call
    x.mul_(0.5);                                    // same tensor, new values, new version
    auto halved = encoder->forward(x);
    EXPECT_TRUE(torch::equal(halved, encoder->forward(x.clone())));
    EXPECT_FALSE(torch::allclose(halved, first));
    auto other = torch::rand({3, 9, 80, 80}).contiguous(at::MemoryFormat::ChannelsLast);
    set_encoder_backend(EncoderBackend::torch);
    auto reference = encoder->forward(other);
    set_encoder_backend(EncoderBackend::onednn);
    EXPECT_TRUE(torch::allclose(encoder->forward(other), reference, 1e-4, 1e-5));
  }
  // Outside the scope: a raw write, same tensor, same version counter.
  const auto before = encoder->forward(x);
  const auto version = x._version();
  float* data = x.data_ptr<float>();
  for (std::int64_t i = 0; i < x.numel(); ++i) data[i] = 1.0f - data[i];
  ASSERT_EQ(x._version(), version);
  EXPECT_FALSE(torch::allclose(encoder->forward(x), before));
  EXPECT_TRUE(torch::equal(encoder->forward(x), encoder->forward(x.clone())));
}

// bench update's probe (framework/torch_common/matmul_census.h), as the host finds it by name.
extern "C" void priorlab_matmul_census_count(int on);
extern "C" char* priorlab_matmul_census_floor(int updates);

namespace {
nlohmann::json census_floor(int updates) {
  char* text = priorlab_matmul_census_floor(updates);
  nlohmann::json out = nlohmann::json::parse(text);
  std::free(text);
  return out;
}
}  // namespace

// The census counts exactly the paper encoder's matmuls (by hand: layer i has rows n*oh*ow of the
// crop its layer above reads, 80 -> 23 -> 11 -> 5 -> 2, patch k*k*ic, oc outputs), only while
// counting is on, and its floor is each shape timed alone.
TEST(MatmulCensus, CountsTheEncodersMatmulsByHandAndTimesTheirFloor) {
  configure_threads(1);
  torch::manual_seed(8);
  Encoder encoder(image_layout());
  auto x = torch::rand({2, 9, 80, 80}).contiguous(at::MemoryFormat::ChannelsLast);
  census_floor(1);  // cleared
  priorlab_matmul_census_count(1);
  for (int i = 0; i < 3; ++i) encoder->forward(x).sum().backward();
  priorlab_matmul_census_count(0);
  encoder->forward(x).sum().backward();  // not counted
  const nlohmann::json floor = census_floor(3);
  // (rows, patch, oc) per layer at batch 2.
  const std::int64_t layers[4][3] = {
      {2 * 23 * 23, 81, 16}, {2 * 11 * 11, 144, 64}, {2 * 5 * 5, 576, 128}, {2 * 2 * 2, 1152, 256}};
  double flops = 0;
  for (int l = 0; l < 4; ++l) {
    const double f = 2.0 * layers[l][0] * layers[l][1] * layers[l][2];
    flops += f * (l == 0 ? 2 : 3);  // forward, weight gradient, and input gradient above the first
  }
  EXPECT_NEAR(floor["gflop_per_update"].get<double>(), flops * 1e-9, 1e-12);
  ASSERT_EQ(floor["shapes"].size(), 11u);
  int forward = 0;
  for (const auto& s : floor["shapes"]) {
    EXPECT_DOUBLE_EQ(s["per_update"].get<double>(), 1.0) << s.dump();
    EXPECT_GT(s["best_gflops"].get<double>(), 0.0);
    if (s["pass"] == "forward") {
      ++forward;
      EXPECT_EQ(s["layout"], "A B^T");
      EXPECT_TRUE(s["bias_relu"].get<bool>());
    }
    if (s["pass"] == "weight gradient") {
      EXPECT_EQ(s["layout"], "A^T B");
    }
  }
  EXPECT_EQ(forward, 4);
  EXPECT_GT(floor["floor_ms"].get<double>(), 0.0);
  EXPECT_GT(floor["matmul_ms_in_update"].get<double>(), 0.0);
  EXPECT_TRUE(census_floor(1)["shapes"].empty());  // the tally was cleared
}

TEST(OneDnnEncoder, RejectsWhatItCannotDo) {
  auto w = torch::rand({16, 9, 3, 3}), b = torch::rand({16});
  EXPECT_THROW(onednn_conv_encoder(torch::rand({1, 4, 80, 80}), {w, b}, {3}), c10::Error);  // channels
  EXPECT_THROW(onednn_conv_encoder(torch::rand({1, 9, 2, 2}), {w, b}, {3}), c10::Error);    // no output
  EXPECT_THROW(onednn_conv_encoder(torch::rand({1, 9, 80, 80}).requires_grad_(), {w, b}, {3}), c10::Error);
  EXPECT_THROW(onednn_conv_encoder(torch::rand({1, 9, 80, 80}), {w}, {3}), c10::Error);
}

namespace {

// x or a parameter as the bf16 matmuls read it: rounded to bfloat16, back in double.
torch::Tensor rounded(const torch::Tensor& t) { return t.to(torch::kBFloat16).to(torch::kDouble); }

double max_abs(const torch::Tensor& t) { return t.abs().max().item<double>(); }

}  // namespace

// One layer in bf16 is exactly the convolution of the bf16-rounded input and weight, summed in
// float (the products of two bfloat16 numbers are exact in float): the double reference on the
// rounded operands agrees to float summation error, the unrounded one only to bf16's 2^-8.
TEST(OneDnnEncoderBf16, OneLayerIsTheConvolutionOfTheRoundedOperandsSummedInFloat) {
  if (!bf16_supported()) GTEST_SKIP() << "no AVX512_BF16 on this CPU";
  configure_threads(1);
  torch::manual_seed(11);
  auto x = torch::rand({4, 9, 80, 80}).contiguous(at::MemoryFormat::ChannelsLast);
  auto w = torch::randn({16, 9, 3, 3}) * 0.2, b = torch::randn({16}) * 0.1;
  auto ours = onednn_conv_encoder(x, {w, b}, {3}, Precision::bf16).to(torch::kDouble);
  auto reference = [&](const torch::Tensor& xd, const torch::Tensor& wd) {
    auto y = torch::relu(torch::conv2d(xd, wd, b.to(torch::kDouble), 3));
    return y.mean({2, 3});
  };
  auto exact = reference(rounded(x), rounded(w));
  auto unrounded = reference(x.to(torch::kDouble), w.to(torch::kDouble));
  const double scale = max_abs(exact);
  EXPECT_GT(scale, 1e-2);
  EXPECT_LT(max_abs(ours - exact), 2e-6 * scale);
  // ... and it is bf16: off the float operands' result by far more than float's rounding.
  EXPECT_GT(max_abs(ours - unrounded), 1e-4 * scale);
  auto fp32 = onednn_conv_encoder(x, {w, b}, {3}, Precision::fp32).to(torch::kDouble);
  EXPECT_LT(max_abs(fp32 - unrounded), 2e-6 * scale);
  // The weight gradient: dW = dY^T P with dY (after the ReLU mask) rounded too (measured: 6e-7).
  auto wv = w.clone().requires_grad_(), bv = b.clone().requires_grad_();
  auto f = onednn_conv_encoder(x, {wv, bv}, {3}, Precision::bf16);
  auto upstream = torch::linspace(-1.0, 1.0, f.numel()).view(f.sizes());
  (f * upstream).sum().backward();
  auto xr = rounded(x), wr = rounded(w).requires_grad_();
  auto y = torch::conv2d(xr, wr, b.to(torch::kDouble), 3);
  const double positions = static_cast<double>(y.size(2) * y.size(3));
  auto dy = rounded((upstream.to(torch::kDouble) / positions).view({4, 16, 1, 1}).expand_as(y) * (y > 0));
  (y * dy).sum().backward();
  const double gscale = max_abs(wr.grad());
  EXPECT_LT(max_abs(wv.grad().to(torch::kDouble) - wr.grad()), 2e-6 * gscale);
}

// The paper's four-layer encoder in bf16 on a replay-like uint8 batch: features and every
// gradient within bf16's rounding (2^-8 per operand, through four layers) of the double
// reference, and closer to it than PyTorch's own bf16 (which rounds every activation and
// gradient too); deterministic; channels-last bytes give exactly the NCHW bytes' bits.
TEST(OneDnnEncoderBf16, StaysWithinBf16RoundingOfTheDoubleReferenceInEveryGradient) {
  if (!bf16_supported()) GTEST_SKIP() << "no AVX512_BF16 on this CPU";
  configure_threads(1);
  torch::manual_seed(12);
  Encoder encoder(image_layout());
  auto bytes = torch::randint(0, 256, {32, 9, 80, 80}, torch::TensorOptions().dtype(torch::kUInt8));
  encoder->to(torch::kDouble);
  auto ref = run_encoder(encoder, bytes.to(torch::kDouble) / 255.0, EncoderBackend::torch);
  encoder->to(torch::kFloat);
  auto fp32 = run_encoder(encoder, bytes, EncoderBackend::onednn);
  set_encoder_precision(*encoder, Precision::bf16);
  EXPECT_EQ(encoder->precision(), Precision::bf16);
  auto ours = run_encoder(encoder, bytes, EncoderBackend::onednn);
  auto again = run_encoder(encoder, bytes, EncoderBackend::onednn);
  auto nhwc = run_encoder(encoder, bytes.contiguous(at::MemoryFormat::ChannelsLast), EncoderBackend::onednn);
  const double fscale = max_abs(ref.features);
  const double ferr = max_abs(ours.features.to(torch::kDouble) - ref.features) / fscale;
  EXPECT_LT(ferr, 2e-2);
  EXPECT_GT(ferr, 10 * max_abs(fp32.features.to(torch::kDouble) - ref.features) / fscale);  // bf16 ran
  EXPECT_TRUE(torch::equal(ours.features, again.features));
  EXPECT_TRUE(torch::equal(ours.features, nhwc.features));
  ASSERT_EQ(ours.grads.size(), ref.grads.size());
  // PyTorch's own bf16 (the whole network and its input in bf16, as autocast would run it) as a
  // yardstick of what bf16 costs in accuracy.
  Encoder torch_bf16(image_layout());
  {
    torch::NoGradGuard no_grad;
    for (std::size_t i = 0; i < encoder->parameters().size(); ++i)
      torch_bf16->parameters()[i].copy_(encoder->parameters()[i]);
  }
  torch_bf16->to(torch::kBFloat16);
  auto yard =
      run_encoder(torch_bf16, (bytes.to(torch::kFloat) / 255.0).to(torch::kBFloat16), EncoderBackend::torch);
  for (std::size_t i = 0; i < ref.grads.size(); ++i) {
    const double scale = max_abs(ref.grads[i]);
    EXPECT_GT(scale, 0.0) << "parameter " << i;
    const auto gy = yard.grads[i].to(torch::kDouble).flatten(),
               go = ours.grads[i].to(torch::kDouble).flatten(), gr = ref.grads[i].flatten();
    auto cosine = [&](const torch::Tensor& g) { return (g.dot(gr) / (g.norm() * gr.norm())).item<double>(); };
    std::printf(
        "parameter %zu: bf16 matmuls off by %.3g of the gradient's size (cosine %.5f); torch in bf16 %.3g "
        "(%.5f)\n",
        i, max_abs(go - gr) / scale, cosine(go), max_abs(gy - gr) / scale, cosine(gy));
    // Measured: 0.10-0.14 and cosines 0.994-0.998 (torch in bf16: 0.11-0.18, 0.992-0.996). The
    // loss's weights sum to zero, so the gradients are sums with much cancellation.
    EXPECT_LT(max_abs(go - gr), 0.2 * scale) << "parameter " << i;
    EXPECT_GT(cosine(go), 0.99) << "parameter " << i;
    EXPECT_GT(cosine(go), cosine(gy)) << "parameter " << i;  // closer than bf16 throughout
    EXPECT_TRUE(torch::equal(ours.grads[i], again.grads[i])) << "parameter " << i;
    EXPECT_TRUE(torch::equal(ours.grads[i], nhwc.grads[i])) << "parameter " << i;
  }
  // Float input (its patches in the other column order) within the same bounds.
  auto from_float = run_encoder(encoder, bytes.to(torch::kFloat) / 255.0, EncoderBackend::onednn);
  EXPECT_LT(max_abs(from_float.features.to(torch::kDouble) - ref.features), 2e-2 * fscale);
}

TEST(OneDnnEncoderBf16, RefusedWhereThereIsNoBf16Path) {
  EnvSpec vectors;
  vectors.obs_shape = {3};
  Encoder vector_encoder(layout_of(vectors));
  EXPECT_THROW(vector_encoder->set_precision(Precision::bf16), std::runtime_error);
  EXPECT_THROW(parse_precision("fp16", "agent: encoder_precision"), std::runtime_error);
  try {
    parse_precision("fp16", "agent: encoder_precision");
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "agent: encoder_precision: 'fp16' is not one of fp32, bf16");
  }
  Encoder encoder(image_layout());
  set_encoder_precision(*encoder, Precision::bf16);
  set_encoder_backend(EncoderBackend::torch);
  EXPECT_THROW(encoder->forward(torch::rand({1, 9, 80, 80})), c10::Error);  // not silently fp32
  EXPECT_THROW(require_bf16("agent: encoder_precision"), std::runtime_error);
  set_encoder_backend(EncoderBackend::onednn);
  if (bf16_supported()) {
    EXPECT_NO_THROW(require_bf16("agent: encoder_precision"));
  }
}

TEST(FusedAdam, StepsLikeLibTorchsAdamAndSharesItsState) {
  torch::manual_seed(5);
  auto init = torch::randn({300, 7});
  auto a = init.clone().requires_grad_(), b = init.clone().requires_grad_();
  auto options = torch::optim::AdamOptions(3e-4).betas({0.5, 0.999});
  torch::optim::Adam reference({a}, options);
  FusedAdam fused({b}, options);
  for (int t = 0; t < 50; ++t) {
    auto g = torch::randn({300, 7}) * (t % 5 + 1);
    a.mutable_grad() = g.clone();
    b.mutable_grad() = g.clone();
    reference.step();
    fused.step();
  }
  EXPECT_GT((a - init).abs().max().item<double>(), 1e-3);  // 50 steps of about lr moved them
  // Float rounding of the same sequence (an ulp of O(1) parameters) and nothing more: a wrong
  // bias correction or moment would be off by a good part of a step (3e-4).
  const double tolerance = 1e-2 * 3e-4;
  EXPECT_LT((a - b).abs().max().item<double>(), tolerance);
  // The state is Adam's own: the fused optimiser's checkpoint loads into LibTorch's Adam and on.
  std::stringstream buffer;
  torch::save(fused, buffer);
  torch::optim::Adam restored({a}, options);
  torch::load(restored, buffer);
  auto g = torch::randn({300, 7});
  a.mutable_grad() = g.clone();
  b.mutable_grad() = g.clone();
  restored.step();
  fused.step();
  EXPECT_LT((a - b).abs().max().item<double>(), tolerance);
}

// A step that turns a parameter NaN or infinite throws, naming the network, at that step; finite
// steps (even large ones) do not.
TEST(FusedAdam, AStepThatMakesAParameterNonFiniteThrowsNamingTheNetwork) {
  auto w = torch::ones({64, 33}).requires_grad_();
  FusedAdam adam({w}, torch::optim::AdamOptions(1e-3), "the test network");
  w.mutable_grad() = torch::full({64, 33}, 1e30f);
  EXPECT_NO_THROW(adam.step());
  auto g = torch::ones({64, 33});
  g[17][5] = std::numeric_limits<float>::quiet_NaN();
  w.mutable_grad() = g;
  try {
    adam.step();
    ADD_FAILURE() << "a NaN gradient went through";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(
                  "Adam step of the test network (lr 0.001000) made a parameter of 2112 values nan or inf"),
              std::string::npos)
        << e.what();
  }
  auto u = torch::ones({8}).requires_grad_();
  FusedAdam absurd({u}, torch::optim::AdamOptions(1e39), "another network");  // lr inf in float
  u.mutable_grad() = torch::ones({8});
  EXPECT_THROW(absurd.step(), std::runtime_error);
}
