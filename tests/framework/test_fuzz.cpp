// Mutation fuzz over the files priorlab reads back (fixed seeds, bounded counts, in the default
// suite): every truncation, bit flip, deletion or appended byte of a checksummed folder is
// refused with one line naming the file; a damaged demonstration file or JSON record gives a
// UserError naming the file or reads cleanly, and never crashes the process.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "core/json_util.h"
#include "host_fixture.h"
#include "priorlab/demo_file.h"
#include "records/checksums.h"

using namespace priorlab;
namespace fs = std::filesystem;

namespace {

std::string read_bytes(const fs::path& p) { return read_text_file(p.string()); }
void write_bytes(const fs::path& p, const std::string& bytes) { std::ofstream(p, std::ios::binary) << bytes; }

enum class Mutation { truncate, flip, append, remove };
const char* to_string(Mutation m) {
  switch (m) {
    case Mutation::truncate:
      return "truncate";
    case Mutation::flip:
      return "flip";
    case Mutation::append:
      return "append";
    case Mutation::remove:
      return "remove";
  }
  return "?";
}

// Applies one mutation to `file`; returns what it did, for the failure message.
std::string mutate(const fs::path& file, Mutation m, std::mt19937_64& rng) {
  std::string bytes = read_bytes(file);
  std::string what = std::string(to_string(m)) + " " + file.filename().string();
  if (m == Mutation::remove) {
    fs::remove(file);
    return what;
  }
  if (m == Mutation::append) {
    bytes.push_back(static_cast<char>(rng() & 0xff));
  } else if (bytes.empty()) {
    bytes = "x";
  } else if (m == Mutation::truncate) {
    std::size_t at = rng() % bytes.size();
    bytes.resize(at);
    what += " at " + std::to_string(at);
  } else {
    std::size_t at = rng() % bytes.size();
    int bit = static_cast<int>(rng() % 8);
    bytes[at] = static_cast<char>(bytes[at] ^ (1 << bit));
    what += " byte " + std::to_string(at) + " bit " + std::to_string(bit);
  }
  write_bytes(file, bytes);
  return what;
}

std::vector<fs::path> files_under(const fs::path& dir) {
  std::vector<fs::path> files;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

// A folder shaped like a checkpoint: a JSON state, an agent folder with a binary blob.
void make_checkpoint_like(const fs::path& dir, std::mt19937_64& rng) {
  fs::create_directories(dir / "agent" / "regulariser");
  write_json_file((dir / "state.json").string(), {{"step", 1200}, {"episode", 7}, {"checkpoint_format", 1}});
  std::string blob(20000, '\0');
  for (auto& c : blob) c = static_cast<char>(rng() & 0xff);
  write_bytes(dir / "agent" / "replay.bin", blob);
  write_bytes(dir / "agent" / "networks.pt", blob.substr(0, 3000));
  write_json_file((dir / "agent" / "regulariser" / "lambda.json").string(), {{"lambda", 0.25}});
}

}  // namespace

TEST(Fuzz, ChecksummedFoldersRefuseEveryMutationNamingTheFile) {
  auto dir = testkit::scratch_dir("c");
  std::mt19937_64 rng(20261217);
  fs::path original = dir / "original";
  make_checkpoint_like(original, rng);
  write_checksums(original.string());
  ASSERT_TRUE(verify_checksums(original.string(), "checkpoint", true));
  const auto files = files_under(original);
  ASSERT_EQ(files.size(), 5u);  // four files and checksums.json
  for (int trial = 0; trial < 300; ++trial) {
    fs::path copy = dir / "copy";
    fs::remove_all(copy);
    fs::copy(original, copy, fs::copy_options::recursive);
    const fs::path target = copy / fs::relative(files[rng() % files.size()], original);
    const Mutation m = static_cast<Mutation>(rng() % 4);
    const std::string what = mutate(target, m, rng);
    try {
      verify_checksums(copy.string(), "checkpoint", true);
      // Only a mutation of checksums.json that leaves it the same JSON may pass (e.g. a flipped
      // bit in whitespace is not possible: flips change bytes; an appended newline is).
      EXPECT_EQ(target.filename(), kChecksumsFile) << what << ": accepted";
      EXPECT_EQ(m, Mutation::append) << what << ": accepted";
    } catch (const UserError& e) {
      const std::string message = e.what();
      EXPECT_NE(message.find(target.filename().string()), std::string::npos) << what << ": " << message;
      EXPECT_EQ(message.find('\n'), std::string::npos) << what << ": not one line: " << message;
    }
  }
}

TEST(Fuzz, AFolderWithoutChecksumsIsReportedAndAnotherVersionRefused) {
  auto dir = testkit::scratch_dir("v");
  std::mt19937_64 rng(1);
  make_checkpoint_like(dir, rng);
  EXPECT_FALSE(verify_checksums(dir.string(), "checkpoint"));
  EXPECT_THROW(verify_checksums(dir.string(), "checkpoint", true), UserError);
  write_checksums(dir.string());
  json list = read_json_file((dir / kChecksumsFile).string());
  list["version"] = kChecksumsVersion + 1;
  write_json_file((dir / kChecksumsFile).string(), list);
  try {
    verify_checksums(dir.string(), "checkpoint");
    ADD_FAILURE() << "a checksum list of another version was accepted";
  } catch (const UserError& e) {
    EXPECT_NE(std::string(e.what()).find("version"), std::string::npos) << e.what();
  }
}

TEST(Fuzz, DamagedDemonstrationFilesGiveOneLineErrorsNeverACrash) {
  auto dir = testkit::scratch_dir("d");
  EnvSpec spec;
  spec.name = "pendulum";
  spec.obs_shape = {3};
  spec.obs_dtype = DType::float32;
  spec.action_dim = 1;
  fs::path original = dir / "demos.h5";
  {
    DemoWriter writer(original.string(), spec, "pendulum_swing_up", "scripted");
    for (int e = 0; e < 3; ++e) {
      DemoEpisode episode;
      episode.scenario = "pendulum";
      episode.style = "scripted";
      episode.flow = e;
      episode.length = 40;
      episode.success = true;
      for (long t = 0; t < episode.length; ++t) {
        for (int i = 0; i < 3; ++i) {
          float v = 0.01f * static_cast<float>(t * 3 + i + e);
          const auto* p = reinterpret_cast<const unsigned char*>(&v);
          episode.obs.insert(episode.obs.end(), p, p + 4);
        }
        episode.actions.push_back(0.1f * static_cast<float>(t % 7));
      }
      writer.add(episode);
    }
  }
  const std::string bytes = read_bytes(original);
  std::mt19937_64 rng(77);
  int refused = 0, read = 0;
  for (int trial = 0; trial < 200; ++trial) {
    fs::path copy = dir / "copy.h5";
    write_bytes(copy, bytes);
    const Mutation m = trial % 2 == 0 ? Mutation::truncate : Mutation::flip;
    const std::string what = mutate(copy, m, rng);
    try {
      DemoReader reader(copy.string());
      for (int e = 0; e < reader.info().episodes; ++e) reader.episode(e);
      ++read;  // a flip in padding or in the data itself: the file is still a demonstration file
    } catch (const UserError& e) {
      ++refused;
      const std::string message = e.what();
      EXPECT_NE(message.find(copy.string()), std::string::npos) << what << ": " << message;
      EXPECT_EQ(message.find('\n'), std::string::npos) << what << ": not one line: " << message;
    }
  }
  EXPECT_GT(refused, 100) << "of 200 mutations, " << read << " read cleanly";
}

TEST(Fuzz, DamagedJsonRecordsGiveOneLineErrorsNamingTheFile) {
  auto dir = testkit::scratch_dir("j");
  json record = {{"status", "complete"},
                 {"stages", {{"train", {{"key", "3fa9c2d0e1b2a4c5"}, {"status", "complete"}}}}},
                 {"result", {{"success_rate", 0.96}, {"episodes", 50}}}};
  fs::path original = dir / "provenance.json";
  write_json_file(original.string(), record);
  const std::string bytes = read_bytes(original);
  std::mt19937_64 rng(5);
  for (int trial = 0; trial < 200; ++trial) {
    write_bytes(original, bytes);
    const std::string what = mutate(original, trial % 2 == 0 ? Mutation::truncate : Mutation::flip, rng);
    try {
      read_json_file(original.string());
    } catch (const UserError& e) {
      const std::string message = e.what();
      EXPECT_EQ(message.rfind(original.string(), 0), 0u) << what << ": " << message;
      EXPECT_EQ(message.find('\n'), std::string::npos) << what << ": " << message;
    } catch (const std::exception& e) {
      ADD_FAILURE() << what << ": not a UserError: " << e.what();
    }
  }
}
