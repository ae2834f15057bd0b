// The encoder's first layer for the four networks that read one batch's s (policy, Q1, Q2, V),
// as the update runs it (four matmuls of N = 16 output channels on the same patch matrix) and
// fused (one matmul of N = 64, and its weight gradient as one): what would fusing buy, and does
// it keep the bits? Issue 34's suspected cause of the update's matmuls running slower inside it
// than alone; docs/agents.md ("The first layer fused: a test") quotes its output.
//
//   g++ -O2 -std=c++17 -o /tmp/first_layer_fusion tools/first_layer_fusion.cpp -ldnnl
//   OMP_NUM_THREADS=1 /tmp/first_layer_fusion                        # this CPU's kernels
//   OMP_NUM_THREADS=1 DNNL_MAX_CPU_ISA=AVX2 /tmp/first_layer_fusion  # the AVX2 class's
//
// Shapes: batch 32, 23 x 23 output positions (M = 16,928 rows), k = 3 over 9 channels (K = 81),
// the forward with the encoder's bias and ReLU, the weight gradient dW = dY^T P with dY read
// transposed from one (M, 64) buffer. Milliseconds per call: best and mean of 30, "cold" with
// 32 MB written before each.
#include <chrono>
#include <cstdio>
#include <cstring>
#include <oneapi/dnnl/dnnl.hpp>
#include <random>
#include <vector>
using namespace dnnl;
using tag = memory::format_tag;
using dt = memory::data_type;
static std::vector<float> junk(8 << 20);
static void flush() {
  for (auto& j : junk) j += 1.0f;
}
int main() {
  engine eng(engine::kind::cpu, 0);
  stream s(eng);
  const memory::dim M = 32 * 23 * 23, K = 81, N = 16, G = 4;
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-1, 1);
  std::vector<float> P(M * K), W(G * N * K), B(G * N), dY(M * G * N);
  for (auto* v : {&P, &W, &B, &dY})
    for (auto& x : *v) x = u(rng);
  for (auto& x : P) x = x > 0 ? x : 0;
  // forward: Y = P W^T (+ bias, relu as the encoder)
  post_ops ops;
  ops.append_eltwise(1.0f, algorithm::eltwise_relu, 0.0f, 0.0f);
  primitive_attr attr;
  attr.set_post_ops(ops);
  auto fwd = [&](memory::dim n, memory::dim ldo) {
    memory::desc src({M, K}, dt::f32, tag::ab), wt({K, n}, dt::f32, memory::dims{1, K}),
        bias({1, n}, dt::f32, tag::ab), dst({M, n}, dt::f32, memory::dims{ldo, 1});
    return std::make_tuple(matmul(matmul::primitive_desc(matmul::desc(src, wt, bias, dst), attr, eng)), src,
                           wt, bias, dst);
  };
  std::vector<float> Ysep(M * G * N), Yfus(M * G * N);
  auto [ms, src, wt, bias, dst] = fwd(N, G * N);  // each writes its 16 columns of the (M, 64) output
  auto [mf, srcf, wtf, biasf, dstf] = fwd(G * N, G * N);
  // weight gradient: dW (n, K) = dY^T (n, M) x P (M, K), dY seen transposed from an (M, 64) buffer
  auto bwd = [&](memory::dim n) {
    memory::desc gt({n, M}, dt::f32, memory::dims{1, G * N}), p({M, K}, dt::f32, tag::ab),
        gw({n, K}, dt::f32, tag::ab);
    return std::make_tuple(matmul(matmul::primitive_desc(matmul::desc(gt, p, gw), eng)), gt, p, gw);
  };
  std::vector<float> dWsep(G * N * K), dWfus(G * N * K);
  auto [bs, gts, ps, gws] = bwd(N);
  auto [bf, gtf, pf, gwf] = bwd(G * N);
  auto run_sep_fwd = [&] {
    for (int g = 0; g < G; ++g)
      ms.execute(s, {{DNNL_ARG_SRC, memory(src, eng, P.data())},
                     {DNNL_ARG_WEIGHTS, memory(wt, eng, W.data() + g * N * K)},
                     {DNNL_ARG_BIAS, memory(bias, eng, B.data() + g * N)},
                     {DNNL_ARG_DST, memory(dst, eng, Ysep.data() + g * N)}});
    s.wait();
  };
  auto run_fus_fwd = [&] {
    mf.execute(s, {{DNNL_ARG_SRC, memory(srcf, eng, P.data())},
                   {DNNL_ARG_WEIGHTS, memory(wtf, eng, W.data())},
                   {DNNL_ARG_BIAS, memory(biasf, eng, B.data())},
                   {DNNL_ARG_DST, memory(dstf, eng, Yfus.data())}});
    s.wait();
  };
  auto run_sep_bwd = [&] {
    for (int g = 0; g < G; ++g)
      bs.execute(s, {{DNNL_ARG_SRC, memory(gts, eng, dY.data() + g * N)},
                     {DNNL_ARG_WEIGHTS, memory(ps, eng, P.data())},
                     {DNNL_ARG_DST, memory(gws, eng, dWsep.data() + g * N * K)}});
    s.wait();
  };
  auto run_fus_bwd = [&] {
    bf.execute(s, {{DNNL_ARG_SRC, memory(gtf, eng, dY.data())},
                   {DNNL_ARG_WEIGHTS, memory(pf, eng, P.data())},
                   {DNNL_ARG_DST, memory(gwf, eng, dWfus.data())}});
    s.wait();
  };
  auto time = [&](auto f, bool cold) {
    double best = 1e9, sum = 0;
    int n = 30;
    for (int i = 0; i < n; ++i) {
      if (cold) flush();
      auto t = std::chrono::steady_clock::now();
      f();
      double d = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count();
      best = std::min(best, d);
      sum += d;
    }
    return std::make_pair(best, sum / n);
  };
  run_sep_fwd();
  run_fus_fwd();
  run_sep_bwd();
  run_fus_bwd();
  std::printf("isa %d; forward bits equal: %s; weight-gradient bits equal: %s\n",
              (int)get_effective_cpu_isa(),
              std::memcmp(Ysep.data(), Yfus.data(), Ysep.size() * 4) == 0 ? "yes" : "NO",
              std::memcmp(dWsep.data(), dWfus.data(), dWsep.size() * 4) == 0 ? "yes" : "NO");
  for (bool cold : {false, true}) {
    auto a = time(run_sep_fwd, cold), b = time(run_fus_fwd, cold), c = time(run_sep_bwd, cold),
         d = time(run_fus_bwd, cold);
    std::printf(
        "%s: forward 4 x N=16 %.3f ms (mean %.3f), 1 x N=64 %.3f (%.3f); weight grad 4 x %.3f (%.3f), fused "
        "%.3f (%.3f)\n",
        cold ? "cold" : "hot ", a.first, a.second, b.first, b.second, c.first, c.second, d.first, d.second);
  }
}
