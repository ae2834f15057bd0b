#include "matmul_census.h"

#include "onednn_common.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <map>
#include <mutex>
#include <string>
#include <tuple>
#include <unordered_map>
#include <vector>

#include <ATen/Parallel.h>
#include <torch/torch.h>
#include <nlohmann/json.hpp>
#include <oneapi/dnnl/dnnl.hpp>

namespace priorlab::nn::census {

namespace {

using tag = dnnl::memory::format_tag;
using dt = dnnl::memory::data_type;
using dims = dnnl::memory::dims;

struct Tally {
  MatmulCall call;
  long count = 0;
  double seconds = 0.0;
};

using Key = std::tuple<std::int64_t, std::int64_t, std::int64_t, bool, bool, bool, bool, std::string>;

struct Census {
  std::atomic<bool> open{false};
  std::mutex mutex;
  std::map<Key, Tally> tallies;
};

Census& state() {
  static Census c;
  return c;
}

double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// The best time of f alone, hot: two calls untimed, then the fastest of at least 5 and at most
// 200 calls, stopping after 50 ms. The fastest, not the mean: a floor.
template <class F>
double best_seconds(F f) {
  f();
  f();
  double best = 1e30, spent = 0.0;
  for (int i = 0; i < 200 && (i < 5 || spent < 0.05); ++i) {
    const double t0 = now();
    f();
    const double t = now() - t0;
    best = std::min(best, t);
    spent += t;
  }
  return best;
}

// c = a b through a oneDNN matmul with the given layouts, timed alone.
double time_onednn(const MatmulCall& c, bool a_t, bool b_t, bool bias_relu) {
  const dt in = c.bf16 ? dt::bf16 : dt::f32;
  const auto a_md =
      a_t ? dnnl::memory::desc({c.m, c.k}, in, dims{1, c.m}) : dnnl::memory::desc({c.m, c.k}, in, tag::ab);
  const auto b_md =
      b_t ? dnnl::memory::desc({c.k, c.n}, in, dims{1, c.k}) : dnnl::memory::desc({c.k, c.n}, in, tag::ab);
  const dnnl::memory::desc bias_md({1, c.n}, dt::f32, tag::ab), c_md({c.m, c.n}, dt::f32, tag::ab);
  const dnnl::primitive_attr attr = bias_relu ? relu_attr() : dnnl::primitive_attr();
  const auto desc =
      bias_relu ? dnnl::matmul::desc(a_md, b_md, bias_md, c_md) : dnnl::matmul::desc(a_md, b_md, c_md);
  dnnl::matmul mm(dnnl::matmul::primitive_desc(desc, attr, cpu_engine()));
  const auto type = c.bf16 ? torch::kBFloat16 : torch::kFloat;
  auto a = torch::rand({c.m * c.k}).to(type), b = torch::rand({c.k * c.n}).to(type);
  auto bias = torch::rand({c.n}), out = torch::empty({c.m * c.n});
  dnnl::stream& stream = cpu_stream();
  std::unordered_map<int, dnnl::memory> args{
      {DNNL_ARG_SRC, dnnl::memory(a_md, cpu_engine(), a.data_ptr())},
      {DNNL_ARG_WEIGHTS, dnnl::memory(b_md, cpu_engine(), b.data_ptr())},
      {DNNL_ARG_DST, dnnl::memory(c_md, cpu_engine(), out.data_ptr())}};
  if (bias_relu) args[DNNL_ARG_BIAS] = dnnl::memory(bias_md, cpu_engine(), bias.data_ptr());
  return best_seconds([&] {
    mm.execute(stream, args);
    stream.wait();
  });
}

// c = a b through at::mm (OpenBLAS's sgemm in this LibTorch), row-major operands.
double time_at_mm(const MatmulCall& c) {
  auto a = torch::rand({c.m, c.k}), b = torch::rand({c.k, c.n}), out = torch::empty({c.m, c.n});
  return best_seconds([&] { at::mm_out(out, a, b); });
}

const char* layout_of(const MatmulCall& c) {
  if (c.a_transposed) return c.b_transposed ? "A^T B^T" : "A^T B";
  return c.b_transposed ? "A B^T" : "A B";
}

nlohmann::json floor_of(int updates) {
  Census& s = state();
  std::lock_guard<std::mutex> lock(s.mutex);
  nlohmann::json shapes = nlohmann::json::array();
  double flops = 0.0, floor = 0.0, inside = 0.0;
  const double per = 1.0 / std::max(1, updates);
  for (const auto& [key, t] : s.tallies) {
    const MatmulCall& c = t.call;
    const double f = 2.0 * static_cast<double>(c.m) * static_cast<double>(c.k) * static_cast<double>(c.n);
    // The candidates: as the update runs it, plain oneDNN, and OpenBLAS (fp32).
    std::vector<std::pair<std::string, double>> times{
        {"as run (oneDNN)", time_onednn(c, c.a_transposed, c.b_transposed, c.bias_relu)},
        {"oneDNN, row-major", time_onednn(c, false, false, false)}};
    if (!c.bf16) times.emplace_back("OpenBLAS (at::mm)", time_at_mm(c));
    const auto best = *std::min_element(times.begin(), times.end(),
                                        [](const auto& x, const auto& y) { return x.second < y.second; });
    nlohmann::json alone = nlohmann::json::object();
    for (const auto& [name, sec] : times) alone[name] = sec * 1e3;
    const double count = static_cast<double>(t.count) * per;
    shapes.push_back({{"pass", c.pass},
                      {"m", c.m},
                      {"k", c.k},
                      {"n", c.n},
                      {"layout", layout_of(c)},
                      {"bias_relu", c.bias_relu},
                      {"dtype", c.bf16 ? "bf16" : "fp32"},
                      {"per_update", count},
                      {"ms_per_call_in_update", t.seconds * 1e3 / static_cast<double>(t.count)},
                      {"ms_per_call_alone", alone},
                      {"best", best.first},
                      {"best_gflops", f / best.second * 1e-9}});
    flops += count * f;
    floor += count * best.second;
    inside += t.seconds * per;
  }
  return {{"shapes", shapes},
          {"threads", at::get_num_threads()},
          {"gflop_per_update", flops * 1e-9},
          {"matmul_ms_in_update", inside * 1e3},
          {"floor_ms", floor * 1e3},
          {"best_gflops", floor > 0 ? flops / floor * 1e-9 : 0.0}};
}

}  // namespace

bool counting() { return state().open.load(std::memory_order_relaxed); }

void record(const MatmulCall& call, double seconds) {
  Census& s = state();
  std::lock_guard<std::mutex> lock(s.mutex);
  Tally& t = s.tallies[Key{call.m, call.k, call.n, call.a_transposed, call.b_transposed, call.bias_relu,
                           call.bf16, call.pass}];
  t.call = call;
  ++t.count;
  t.seconds += seconds;
}

}  // namespace priorlab::nn::census

// The bench's probe (matmul_census.h): the only symbols a torch plugin exports beside its
// descriptor. C linkage, so the host finds them by name in each library it loaded.
extern "C" __attribute__((visibility("default"))) void priorlab_matmul_census_count(int on) {
  priorlab::nn::census::state().open = on != 0;
}

extern "C" __attribute__((visibility("default"))) char* priorlab_matmul_census_floor(int updates) {
  auto& s = priorlab::nn::census::state();
  s.open = false;
  std::string text;
  try {
    text = priorlab::nn::census::floor_of(updates).dump();
  } catch (const std::exception& e) {
    text = nlohmann::json{{"error", e.what()}}.dump();
  }
  {
    std::lock_guard<std::mutex> lock(s.mutex);
    s.tallies.clear();
  }
  char* out = static_cast<char*>(std::malloc(text.size() + 1));
  if (out) std::memcpy(out, text.c_str(), text.size() + 1);
  return out;
}
