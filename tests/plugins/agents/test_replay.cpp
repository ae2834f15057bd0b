// Replay round trips: stacked frames stored once, s and s' recovered exactly across episode
// boundaries and across the ring's wrap-around, terminal vs truncated flags, the network layout
// of a gathered batch, save/load.
#include <gtest/gtest.h>

#include <random>

#include "host_fixture.h"
#include "priorlab/torch/threads.h"
#include "replay.h"

using namespace priorlab;
using namespace priorlab::agents;

namespace {

EnvSpec image_spec() {
  EnvSpec s;
  s.name = "frames";
  s.obs_shape = {4, 4, 9};
  s.obs_dtype = DType::uint8;
  s.action_dim = 2;
  return s;
}

struct Step {
  std::vector<unsigned char> obs, next;
  float action[2];
  double reward;
  bool terminated, truncated, start;
};

// Episodes of a stacking environment: frame HWC (4, 4, 3), stack (oldest first) along channels;
// a reset repeats the first frame. `stacking` false: every observation is fresh noise.
std::vector<Step> episodes(const std::vector<int>& lengths, bool stacking, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> byte(0, 255);
  auto frame = [&] {
    std::vector<unsigned char> f(48);
    for (auto& b : f) b = static_cast<unsigned char>(byte(rng));
    return f;
  };
  auto stack = [](const std::vector<std::vector<unsigned char>>& f) {
    std::vector<unsigned char> obs(144);
    for (int p = 0; p < 16; ++p)
      for (int k = 0; k < 3; ++k)
        for (int c = 0; c < 3; ++c) obs[p * 9 + k * 3 + c] = f[k][p * 3 + c];
    return obs;
  };
  std::vector<Step> out;
  int e = 0;
  for (int len : lengths) {
    std::vector<std::vector<unsigned char>> f{frame()};
    f.push_back(f[0]);
    f.push_back(f[0]);
    std::vector<unsigned char> obs = stack(f);
    for (int t = 0; t < len; ++t) {
      Step s;
      s.obs = obs;
      if (stacking) {
        f.erase(f.begin());
        f.push_back(frame());
        s.next = stack(f);
      } else {
        s.next = stack({frame(), frame(), frame()});
      }
      s.action[0] = 0.01f * static_cast<float>(out.size());
      s.action[1] = -s.action[0];
      s.reward = static_cast<double>(out.size());
      const bool last = t + 1 == len;
      s.terminated = last && e % 2 == 0;
      s.truncated = last && e % 2 == 1;
      s.start = t == 0;
      obs = s.next;
      out.push_back(std::move(s));
    }
    ++e;
  }
  return out;
}

void feed(ReplayBuffer& r, const std::vector<Step>& steps) {
  for (const auto& s : steps)
    r.add(Transition{s.obs.data(), s.action, s.reward, s.next.data(), s.terminated, s.truncated, s.start});
}

void expect_contents(const ReplayBuffer& r, const std::vector<Step>& steps) {
  std::vector<unsigned char> got(144);
  const long first = static_cast<long>(steps.size()) - r.size();
  for (long i = 0; i < r.size(); ++i) {
    const Step& s = steps[first + i];
    r.observation(i, false, got.data());
    ASSERT_EQ(got, s.obs) << "s of transition " << first + i;
    r.observation(i, true, got.data());
    ASSERT_EQ(got, s.next) << "s' of transition " << first + i;
    EXPECT_EQ(r.terminated(i), s.terminated);
    EXPECT_EQ(r.truncated(i), s.truncated);
    EXPECT_FLOAT_EQ(r.reward(i), static_cast<float>(s.reward));
    EXPECT_FLOAT_EQ(r.action(i)[0], s.action[0]);
  }
}

}  // namespace

TEST(Replay, StackedFramesRoundTripAcrossEpisodesAndStoreEachFrameOnce) {
  nn::configure_threads(1);
  auto steps = episodes({7, 3, 1, 12, 5}, true, 1);
  ReplayBuffer r(image_spec(), 100, 3, false);
  feed(r, steps);
  EXPECT_EQ(r.frames_per_obs(), 3);
  EXPECT_EQ(r.size(), 28);
  // One frame per step plus a fresh stack of 3 per episode: nothing stored twice.
  EXPECT_EQ(r.frames_written(), 28 + 3 * 5);
  expect_contents(r, steps);
}

TEST(Replay, WrapAroundEvictsWholeTransitionsOnly) {
  auto steps = episodes({9, 4, 13, 2, 8, 11, 6, 1, 7}, true, 2);
  ReplayBuffer r(image_spec(), 10, 3, false);
  feed(r, steps);
  EXPECT_EQ(r.size(), 10);
  expect_contents(r, steps);
}

TEST(Replay, NonStackingObservationsAreStillExact) {
  auto steps = episodes({5, 6}, false, 3);
  ReplayBuffer r(image_spec(), 8, 3, false);
  feed(r, steps);
  expect_contents(r, steps);
}

TEST(Replay, GatherGivesTheNetworkLayoutAndSaveLoadRoundTrips) {
  auto steps = episodes({6, 9, 4}, true, 4);
  ReplayBuffer r(image_spec(), 12, 3, false);
  feed(r, steps);
  ReplayBatch b = r.make_batch(5);
  const std::vector<long> picked{0, 3, 7, 11, 2};
  r.gather(picked, b);
  std::vector<unsigned char> env(144);
  // The stored bytes in NCHW, exactly the environment's HWC stack transposed, for s and s'.
  EXPECT_EQ(b.obs.scalar_type(), torch::kUInt8);
  EXPECT_TRUE(b.obs.is_contiguous());
  for (int j = 0; j < 5; ++j)
    for (bool next : {false, true}) {
      r.observation(picked[j], next, env.data());
      auto chw = torch::from_blob(env.data(), {4, 4, 9}, torch::kUInt8).permute({2, 0, 1});
      EXPECT_TRUE(torch::equal((next ? b.next_obs : b.obs)[j], chw)) << j << next;
    }
  auto dir = testkit::scratch_dir("replay");
  r.save((dir / "replay.bin").string());
  ReplayBuffer loaded(image_spec(), 12, 3, false);
  loaded.load((dir / "replay.bin").string());
  expect_contents(loaded, steps);
  // And it continues like the original.
  auto more = episodes({3}, true, 5);
  feed(r, more);
  feed(loaded, more);
  std::vector<unsigned char> a(144), c(144);
  for (long i = 0; i < r.size(); ++i) {
    r.observation(i, true, a.data());
    loaded.observation(i, true, c.data());
    ASSERT_EQ(a, c);
  }
  ReplayBuffer other(image_spec(), 13, 3, false);
  EXPECT_THROW(other.load((dir / "replay.bin").string()), std::runtime_error);
}

TEST(Replay, VectorObservationsAndCachedPriorAnswers) {
  EnvSpec spec;
  spec.obs_shape = {3};
  spec.action_dim = 1;
  ReplayBuffer r(spec, 4, 3, true);
  for (int t = 0; t < 6; ++t) {
    float obs[3] = {1.0f * t, 2.0f * t, 3.0f * t}, next[3] = {1.0f * (t + 1), 2.0f * (t + 1), 3.0f * (t + 1)};
    float a = 0.1f * t, m = 0.5f * t, s = 0.1f + t;
    r.add(Transition{obs, &a, 1.0 * t, next, false, t == 5, t == 0}, &m, &s);
  }
  ReplayBatch b = r.make_batch(2);
  r.gather({0, 3}, b);  // transitions 2 and 5
  EXPECT_FLOAT_EQ(b.obs[0][1].item<float>(), 4.0f);
  EXPECT_FLOAT_EQ(b.next_obs[1][2].item<float>(), 18.0f);
  EXPECT_FLOAT_EQ(b.prior_mean[0][0].item<float>(), 1.0f);
  EXPECT_FLOAT_EQ(b.prior_std[1][0].item<float>(), 5.1f);
  EXPECT_FLOAT_EQ(b.truncated[1].item<float>(), 1.0f);
  EXPECT_FLOAT_EQ(b.terminated[1].item<float>(), 0.0f);
}
