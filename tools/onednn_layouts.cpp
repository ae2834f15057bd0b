// The image encoder's matmuls alone, timed in every operand layout the encoder could hand to
// oneDNN: are the transposed operands (the weight in the forward pass, dY in the weight
// gradient) what keeps bf16 from its 2x? docs/agents.md ("bf16, opt-in") quotes its output.
//
//   g++ -O3 -march=native -o /tmp/onednn_layouts tools/onednn_layouts.cpp -ldnnl
//   OMP_NUM_THREADS=1 /tmp/onednn_layouts            # hot: the operands stay in cache
//   OMP_NUM_THREADS=1 /tmp/onednn_layouts --cold     # 64 MB written between calls
//
// Shapes: the paper's encoder at batch 32 as onednn_encoder.cpp runs it (rows m = 32 x output
// positions, oc output channels, kd = k x k x input channels). Milliseconds per call, mean of 50
// after 5 untimed. "copy" is the cost of writing dY transposed while rounding it, the change the
// layout would need.
#include <oneapi/dnnl/dnnl.hpp>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <unordered_map>
#include <vector>

namespace {

using dt = dnnl::memory::data_type;
using dims = dnnl::memory::dims;

dnnl::engine engine(dnnl::engine::kind::cpu, 0);
dnnl::stream stream(engine);
bool cold = false;
std::vector<char> junk(64 << 20);

std::uint16_t bf16(float f) {
  std::uint32_t u;
  std::memcpy(&u, &f, 4);
  return static_cast<std::uint16_t>((u + 0x7fffu + ((u >> 16) & 1u)) >> 16);
}

double now_ms() {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// C = A B with A (M, K) and B (K, N) in the given strides; C row-major float.
double time_matmul(dt type, long M, long K, long N, dims a_strides, dims b_strides, void* a, void* b,
                   float* c) {
  dnnl::memory::desc ad({M, K}, type, a_strides), bd({K, N}, type, b_strides),
      cd({M, N}, dt::f32, dims{N, 1});
  dnnl::matmul p(dnnl::matmul::primitive_desc(dnnl::matmul::desc(ad, bd, cd), engine));
  std::unordered_map<int, dnnl::memory> args{{DNNL_ARG_SRC, dnnl::memory(ad, engine, a)},
                                             {DNNL_ARG_WEIGHTS, dnnl::memory(bd, engine, b)},
                                             {DNNL_ARG_DST, dnnl::memory(cd, engine, c)}};
  for (int i = 0; i < 5; ++i) p.execute(stream, args);
  double total = 0;
  for (int i = 0; i < 50; ++i) {
    if (cold)
      for (std::size_t j = 0; j < junk.size(); j += 64) ++junk[j];
    const double t = now_ms();
    p.execute(stream, args);
    total += now_ms() - t;
  }
  return total / 50;
}

}  // namespace

int main(int argc, char** argv) {
  cold = argc > 1 && std::string(argv[1]) == "--cold";
  struct Shape {
    long m, oc, kd;
  };
  const Shape shapes[] = {{16928, 16, 81}, {3872, 64, 144}, {800, 128, 576}, {128, 256, 1152}};
  std::printf("%s caches; ms per call\n", cold ? "cold" : "hot");
  for (const auto type : {dt::f32, dt::bf16}) {
    const bool half = type == dt::bf16;
    const std::size_t size = half ? 2 : 4;
    for (const auto& s : shapes) {
      const long m = s.m, oc = s.oc, kd = s.kd;
      std::vector<float> dy_f(m * oc), out(m * kd + oc * kd + m * oc);
      for (auto& v : dy_f) v = static_cast<float>(std::rand() % 1000) / 1000.0f - 0.5f;
      std::vector<char> dy(m * oc * size), dy_t(m * oc * size), patches(m * kd * size), w(oc * kd * size);
      auto fill = [&](std::vector<char>& buf, long n) {
        for (long i = 0; i < n; ++i) {
          const float v = static_cast<float>(std::rand() % 1000) / 1000.0f - 0.5f;
          if (half)
            reinterpret_cast<std::uint16_t*>(buf.data())[i] = bf16(v);
          else
            reinterpret_cast<float*>(buf.data())[i] = v;
        }
      };
      fill(dy, m * oc);
      fill(patches, m * kd);
      fill(w, oc * kd);
      // Forward Y = P W^T: W^T as a strided view of W (what the encoder does) or W^T written out.
      const double fwd_view =
          time_matmul(type, m, kd, oc, {kd, 1}, {1, kd}, patches.data(), w.data(), out.data());
      const double fwd_copy =
          time_matmul(type, m, kd, oc, {kd, 1}, {oc, 1}, patches.data(), w.data(), out.data());
      // Weight gradient dW = dY^T P: dY^T as a view of dY (the encoder) or written transposed.
      const double wg_view =
          time_matmul(type, oc, m, kd, {1, oc}, {kd, 1}, dy.data(), patches.data(), out.data());
      const double wg_copy =
          time_matmul(type, oc, m, kd, {m, 1}, {kd, 1}, dy_t.data(), patches.data(), out.data());
      // Data gradient dP = dY W: both plain already.
      const double dg = time_matmul(type, m, oc, kd, {oc, 1}, {kd, 1}, dy.data(), w.data(), out.data());
      // What writing dY transposed (and rounded, in bf16) costs.
      const double t = now_ms();
      for (int r = 0; r < 50; ++r)
        for (long i = 0; i < m; ++i)
          for (long o = 0; o < oc; ++o) {
            if (half)
              reinterpret_cast<std::uint16_t*>(dy_t.data())[o * m + i] = bf16(dy_f[i * oc + o]);
            else
              reinterpret_cast<float*>(dy_t.data())[o * m + i] = dy_f[i * oc + o];
          }
      const double copy = (now_ms() - t) / 50;
      std::printf(
          "%s m=%5ld oc=%3ld kd=%4ld | forward: W^T view %.3f, written %.3f | weight grad: dY^T view %.3f, "
          "written %.3f (+ copy %.3f) | data grad %.3f\n",
          half ? "bf16" : "fp32", m, oc, kd, fwd_view, fwd_copy, wg_view, wg_copy, copy, dg);
    }
  }
  return 0;
}
