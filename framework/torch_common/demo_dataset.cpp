#include "priorlab/torch/demo_dataset.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <random>
#include <stdexcept>
#include "priorlab/seeds.h"

namespace priorlab {

namespace {
// A demonstration dataset's held-out split and action noise, from its seed (fixed: changing it changes every
// result computed with it).
constexpr std::uint64_t heldout_split_stream(std::uint64_t seed) {
  return splitmix64(seed ^ 0x5EED5B1175ULL);
}
constexpr std::uint64_t action_noise_stream(std::uint64_t seed) { return splitmix64(seed ^ 0xA55A0015EULL); }
}  // namespace

float prepare_action(float raw, float noise, float low, float high) {
  float a = raw + noise;
  if (high > low) a = std::min(high, std::max(low, a));
  return normalise_action(a, low, high);
}

DemoData load_demo_data(const std::string& path, const DemoDataOptions& options) {
  DemoReader reader(path);
  DemoData data;
  data.info = reader.info();
  const auto& info = data.info;
  const int available = info.episodes;
  int selected = options.demo_count > 0 ? options.demo_count : available;
  if (selected > available)
    throw std::runtime_error(path + ": demo_count " + std::to_string(options.demo_count) +
                             " but the file holds " + std::to_string(available) + " demonstrations");
  if (selected < 1) throw std::runtime_error(path + ": no demonstrations to fit a prior on");

  int heldout = 0;
  if (options.heldout_fraction > 0 && selected >= 2)
    heldout = std::clamp(static_cast<int>(std::lround(options.heldout_fraction * selected)), 1, selected - 1);
  std::vector<int> order(selected);
  std::iota(order.begin(), order.end(), 0);
  std::mt19937_64 split_rng(heldout_split_stream(options.seed));
  std::shuffle(order.begin(), order.end(), split_rng);
  std::vector<bool> is_heldout(selected, false);
  for (int i = 0; i < heldout; ++i) is_heldout[order[i]] = true;

  // One noise stream over the demonstrations in file order: the same file and seed give the
  // same targets whatever is held out.
  std::mt19937_64 noise_rng(action_noise_stream(options.seed));
  std::normal_distribution<float> normal(0.0f, 1.0f);
  const int dim = info.action_dim();
  const std::size_t obs_bytes = info.obs_bytes();
  // Reserved from the headers: 40 demonstrations of 80x80x9 frames are about 350 MB.
  std::int64_t frames[2] = {0, 0};
  for (int d = 0; d < selected; ++d) frames[is_heldout[d] ? 1 : 0] += reader.episode_header(d).length;
  data.train.obs.reserve(static_cast<std::size_t>(frames[0]) * obs_bytes);
  data.heldout.obs.reserve(static_cast<std::size_t>(frames[1]) * obs_bytes);
  for (int d = 0; d < selected; ++d) {
    DemoEpisode e = reader.episode(d);
    DemoSplit& split = is_heldout[d] ? data.heldout : data.train;
    split.demos.push_back(d);
    split.obs.insert(split.obs.end(), e.obs.begin(), e.obs.begin() + static_cast<long>(e.length * obs_bytes));
    for (long t = 0; t < e.length; ++t)
      for (int k = 0; k < dim; ++k) {
        float noise =
            options.action_noise > 0 ? static_cast<float>(options.action_noise) * normal(noise_rng) : 0.0f;
        split.actions.push_back(
            prepare_action(e.actions[t * dim + k], noise, info.action_low[k], info.action_high[k]));
      }
    split.samples += e.length;
  }
  if (data.train.samples == 0)
    throw std::runtime_error(path + ": the selected demonstrations hold no frames to train on");
  return data;
}

}  // namespace priorlab
