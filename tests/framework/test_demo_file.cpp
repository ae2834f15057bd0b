// Demonstration files: round trip, resume of an interrupted collection, clear errors for
// truncated or foreign files, and the documented layout as h5py sees it.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>

#include "core/json_util.h"
#include "core/schema.h"
#include "host_fixture.h"
#include "priorlab/demo_file.h"

using namespace priorlab;

namespace {
EnvSpec image_spec() {
  EnvSpec s;
  s.name = "left_turn";
  s.obs_shape = {4, 4, 9};
  s.obs_dtype = DType::uint8;
  s.action_dim = 2;
  s.action_low = {0.0f, -1.0f};
  s.action_high = {10.0f, 1.0f};
  s.action_names = {"target_speed_mps", "lane_change"};
  return s;
}
DemoEpisode episode(const EnvSpec& s, long length, int flow) {
  DemoEpisode e;
  e.scenario = "left_turn";
  e.style = "aggressive";
  e.flow = flow;
  e.seed = 1234567890123ULL;
  e.success = true;
  e.length = length;
  for (long t = 0; t < length; ++t) {
    for (std::size_t i = 0; i < s.obs_bytes(); ++i)
      e.obs.push_back(static_cast<unsigned char>((t * 7 + i) % 256));
    e.actions.push_back(2.0f * t);
    e.actions.push_back(t % 2 ? 1.0f : 0.0f);
    e.rewards.push_back(t + 1 < length ? 0.001f * t : 1.0f);  // shaped steps, then the success
    e.dones.push_back(t + 1 < length ? 0 : 1);
  }
  return e;
}
}  // namespace

TEST(DemoFile, RoundTripAndAppend) {
  auto dir = testkit::scratch_dir("d");
  std::string path = (dir / "demos.h5").string();
  EnvSpec s = image_spec();
  {
    DemoWriter w(path, s, "scripted", "aggressive");
    w.add(episode(s, 3, 0));
    w.set_attempts(2);
  }
  {
    DemoWriter w(path, s, "scripted", "aggressive");  // reopened: appends
    EXPECT_EQ(w.episodes(), 1);
    EXPECT_EQ(w.attempts(), 2);
    w.add(episode(s, 5, 1));
  }
  DemoReader r(path);
  EXPECT_EQ(r.info().episodes, 2);
  EXPECT_EQ(r.info().env, "left_turn");
  EXPECT_EQ(r.info().obs_shape, (std::vector<std::int64_t>{4, 4, 9}));
  EXPECT_EQ(r.info().action_high, (std::vector<float>{10.0f, 1.0f}));
  EXPECT_EQ(r.info().action_names, (std::vector<std::string>{"target_speed_mps", "lane_change"}));
  DemoEpisode e = r.episode(1);
  DemoEpisode expected = episode(s, 5, 1);
  EXPECT_EQ(e.length, 5);
  EXPECT_EQ(e.flow, 1);
  EXPECT_EQ(e.seed, expected.seed);
  EXPECT_EQ(e.style, "aggressive");
  EXPECT_EQ(e.obs, expected.obs);
  EXPECT_EQ(e.actions, expected.actions);
  EXPECT_EQ(e.rewards, expected.rewards);
  EXPECT_EQ(e.dones, expected.dones);
  EXPECT_FALSE(e.rewards_recomputed);
  EXPECT_FLOAT_EQ(normalise_action(10.0f, 0.0f, 10.0f), 1.0f);
  EXPECT_FLOAT_EQ(normalise_action(5.0f, 0.0f, 10.0f), 0.0f);
  EXPECT_FLOAT_EQ(raw_action(-1.0f, 0.0f, 10.0f), 0.0f);

  json summary = inspect_demos(path);
  Schema schema = Schema::from_json(
      read_json_file(std::string(PRIORLAB_TEST_SOURCE_DIR) + "/schemas/demonstrations.schema.json"),
      "demonstrations");
  for (const auto& e : schema.validate(summary)) ADD_FAILURE() << e.pointer << ": " << e.message;
  EXPECT_EQ(summary["episodes"], 2);
  EXPECT_EQ(summary["steps"], 8);
  long total = 0;
  for (long c : summary["action_histograms"][0]["counts"]) total += c;
  EXPECT_EQ(total, 8);
  EXPECT_EQ(summary["rewards"]["terminal_steps"], 2);
  EXPECT_EQ(summary["rewards"]["recomputed_episodes"], 0);
}

// Rewards and dones must be one per step, or absent (then read as recomputed).
TEST(DemoFile, AnEpisodeWithoutRewardsReadsTheSparseRewardOfItsOutcome) {
  auto dir = testkit::scratch_dir("d");
  std::string path = (dir / "demos.h5").string();
  EnvSpec s = image_spec();
  {
    DemoWriter w(path, s, "scripted", "aggressive");
    DemoEpisode wrong = episode(s, 3, 0);
    wrong.rewards.pop_back();
    EXPECT_THROW(w.add(wrong), std::invalid_argument);
    DemoEpisode success = episode(s, 3, 0), failure = episode(s, 4, 1);
    success.rewards.clear();
    success.dones.clear();
    failure.rewards.clear();
    failure.dones.clear();
    failure.success = false;
    w.add(success);
    w.add(failure);
  }
  DemoReader r(path);
  DemoEpisode a = r.episode(0), b = r.episode(1);
  EXPECT_TRUE(a.rewards_recomputed);
  EXPECT_EQ(a.rewards, (std::vector<float>{0.0f, 0.0f, 1.0f}));
  EXPECT_EQ(a.dones, (std::vector<std::uint8_t>{0, 0, 1}));
  EXPECT_EQ(b.rewards, (std::vector<float>(4, 0.0f)));  // a failure's cause was not recorded
  EXPECT_EQ(b.dones, (std::vector<std::uint8_t>(4, 0)));
  json summary = inspect_demos(path);
  EXPECT_EQ(summary["rewards"]["recomputed_episodes"], 2);
  EXPECT_NE(format_demo_summary(summary).find("2 episode(s) without recorded rewards"), std::string::npos)
      << format_demo_summary(summary);
}

TEST(DemoFile, TruncatedAndForeignFilesGetClearErrors) {
  auto dir = testkit::scratch_dir("d");
  std::string path = (dir / "demos.h5").string();
  EnvSpec s = image_spec();
  {
    DemoWriter w(path, s, "scripted", "aggressive");
    w.add(episode(s, 40, 0));
  }
  auto size = std::filesystem::file_size(path);
  std::filesystem::resize_file(path, size / 2);
  auto expect_user_error = [](const std::string& file, const std::string& text) {
    try {
      DemoReader r(file);
      r.episode(0);
      ADD_FAILURE() << "no error for " << file;
    } catch (const UserError& e) {
      EXPECT_NE(std::string(e.what()).find(file), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
    }
  };
  expect_user_error(path, "");
  std::string text_file = (dir / "notes.h5").string();
  std::ofstream(text_file) << "this is not HDF5\n";
  expect_user_error(text_file, "not an HDF5 file");
  expect_user_error((dir / "missing.h5").string(), "no such file");
}

TEST(DemoFile, H5pyFindsTheDocumentedLayout) {
  if (std::system("/usr/bin/python3 -c 'import h5py' 2>/dev/null") != 0)
    FAIL() << "Debian python3-h5py missing: run tools/bootstrap";
  auto dir = testkit::scratch_dir("d");
  std::string path = (dir / "demos.h5").string();
  EnvSpec s = image_spec();
  {
    DemoWriter w(path, s, "scripted", "aggressive");
    w.add(episode(s, 3, 4));
  }
  std::string script = (dir / "check.py").string();
  std::ofstream(script) << R"(import sys, h5py
f = h5py.File(sys.argv[1], 'r')
d = f['data']
assert d.attrs['format_version'] == 2
assert d.attrs['env'] == 'left_turn', d.attrs['env']
obs = d['demo_0/obs']; act = d['demo_0/actions']
assert obs.dtype == 'uint8' and obs.shape == (3, 4, 4, 9), (obs.dtype, obs.shape)
assert act.dtype == 'float32' and act.shape == (3, 2), (act.dtype, act.shape)
assert list(act[:, 0]) == [0.0, 2.0, 4.0]
rew = d['demo_0/rewards']; done = d['demo_0/dones']
assert rew.dtype == 'float32' and rew.shape == (3,), (rew.dtype, rew.shape)
assert abs(rew[1] - 0.001) < 1e-9 and rew[0] == 0.0 and rew[2] == 1.0
assert done.dtype == 'uint8' and list(done[:]) == [0, 0, 1], list(done[:])
a = d['demo_0'].attrs
assert a['scenario'] == 'left_turn' and a['style'] == 'aggressive' and a['flow'] == 4
assert a['success'] == 1 and a['length'] == 3 and a['seed'] == 1234567890123
print('ok')
)";
  std::string cmd = "/usr/bin/python3 '" + script + "' '" + path + "'";
  EXPECT_EQ(std::system(cmd.c_str()), 0);
}

// A file of format 1 (before rewards were kept: made here from a format 2 file by h5py, as the
// old writer laid it out) still loads, its rewards recomputed and said so.
TEST(DemoFile, FormatOneFilesStillLoadWithRecomputedRewards) {
  if (std::system("/usr/bin/python3 -c 'import h5py' 2>/dev/null") != 0)
    FAIL() << "Debian python3-h5py missing: run tools/bootstrap";
  auto dir = testkit::scratch_dir("d");
  std::string path = (dir / "old.h5").string();
  EnvSpec s = image_spec();
  {
    DemoWriter w(path, s, "scripted", "aggressive");
    w.add(episode(s, 3, 4));
  }
  std::string script = (dir / "downgrade.py").string();
  std::ofstream(script) << R"(import sys, h5py
f = h5py.File(sys.argv[1], 'r+')
del f['data/demo_0/rewards']
del f['data/demo_0/dones']
f['data'].attrs['format_version'] = 1
)";
  ASSERT_EQ(std::system(("/usr/bin/python3 '" + script + "' '" + path + "'").c_str()), 0);
  DemoReader r(path);
  EXPECT_EQ(r.info().format_version, 1);
  DemoEpisode e = r.episode(0);
  EXPECT_TRUE(e.rewards_recomputed);
  EXPECT_EQ(e.rewards, (std::vector<float>{0.0f, 0.0f, 1.0f}));
  EXPECT_EQ(e.dones, (std::vector<std::uint8_t>{0, 0, 1}));
  EXPECT_EQ(e.actions, episode(s, 3, 4).actions);
}
