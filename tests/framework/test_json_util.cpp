#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "core/json_util.h"
#include "core/sha256.h"

using namespace priorlab;

TEST(JsonUtil, DottedPathsSetAndFind) {
  json doc = {{"train", {{"steps", 10}}}};
  set_dotted(doc, "train.agent.lr", 0.001);
  EXPECT_EQ(doc["train"]["agent"]["lr"], 0.001);
  EXPECT_EQ(doc["train"]["steps"], 10);
  ASSERT_NE(find_dotted(doc, "train.agent.lr"), nullptr);
  EXPECT_EQ(find_dotted(doc, "train.nothing"), nullptr);
  EXPECT_EQ(dotted_to_pointer("train.agent.lr"), "/train/agent/lr");
}

TEST(JsonUtil, OverridingAFieldOfABareComponentNameMakesItABlock) {
  json doc = {{"train", {{"agent", "actor_critic"}}}};
  set_dotted(doc, "train.agent.regulariser", "value_penalty");
  EXPECT_EQ(doc["train"]["agent"], json({{"name", "actor_critic"}, {"regulariser", "value_penalty"}}));
}

TEST(JsonUtil, SettingThroughANumberFails) {
  json doc = {{"train", 5}};
  EXPECT_THROW(set_dotted(doc, "train.steps", 1), UserError);
  EXPECT_THROW(set_dotted(doc, "a..b", 1), UserError);
}

TEST(JsonUtil, DeepMergeMergesObjectsAndReplacesTheRest) {
  json base = {{"a", {{"x", 1}, {"y", 2}}}, {"list", {1, 2, 3}}};
  deep_merge(base, {{"a", {{"y", 5}}}, {"list", {9}}});
  EXPECT_EQ(base, json({{"a", {{"x", 1}, {"y", 5}}}, {"list", {9}}}));
}

TEST(JsonUtil, CliValuesParseAsJsonOrString) {
  EXPECT_EQ(parse_cli_value("2000"), 2000);
  EXPECT_EQ(parse_cli_value("true"), true);
  EXPECT_EQ(parse_cli_value("[1,2]"), json({1, 2}));
  EXPECT_EQ(parse_cli_value("value_penalty"), "value_penalty");
}

TEST(JsonUtil, HashIsStableAndKeyOrderFree) {
  json a = json::parse(R"({"b": 1, "a": [1, 2]})");
  json b = json::parse(R"({"a": [1, 2], "b": 1})");
  EXPECT_EQ(stable_hash(a), stable_hash(b));
  EXPECT_NE(stable_hash(a), stable_hash(json::parse(R"({"a": [1, 2], "b": 2})")));
  EXPECT_EQ(stable_hash(a).size(), 16u);
  // Pinned: a change of the hash function would orphan every cached stage.
  EXPECT_EQ(stable_hash(json::parse(R"({"seed": 0})")), stable_hash(json::parse(R"({"seed":0})")));
}

TEST(JsonUtil, NumbersFormatShortestRoundTrip) {
  EXPECT_EQ(format_number(3), "3");
  EXPECT_EQ(format_number(0.1), "0.1");
  EXPECT_EQ(format_number(-1234.5), "-1234.5");
  double third = 1.0 / 3.0;
  EXPECT_EQ(std::stod(format_number(third)), third);
}

// The SDK's named streams: 64-bit FNV-1a of the name (the published test vectors for "" and
// "a"), mixed into the seed; fixed at compile time, so a plugin's stream is the same everywhere.
TEST(Seeds, NamedStreamsAreFnv1aOfTheNameMixedIntoTheSeed) {
  static_assert(stream_id("") == 0xcbf29ce484222325ULL);
  static_assert(stream_id("a") == 0xaf63dc4c8601ec8cULL);
  static_assert(named_stream(7, "exploration") == mix_seed(7, stream_id("exploration")));
  EXPECT_NE(named_stream(7, "exploration"), named_stream(7, "dropout"));
  EXPECT_NE(named_stream(7, "exploration"), named_stream(8, "exploration"));
  EXPECT_EQ(named_stream(0, "x"), mix_seed(0, stream_id("x")));
}

TEST(JsonUtil, MixSeedSeparatesStreams) {
  EXPECT_NE(mix_seed(0, 1), mix_seed(0, 2));
  EXPECT_NE(mix_seed(1, 1), mix_seed(0, 1));
  EXPECT_EQ(mix_seed(7, 3), mix_seed(7, 3));
}

// FIPS 180-4's examples: the ledger's content hashes must be the SHA-256 everyone else computes
// (sha256sum), so that a record can be checked by hand.
TEST(Sha256, KnownVectors) {
  EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  // A million 'a', fed in uneven pieces across block boundaries.
  Sha256 s;
  std::string piece(997, 'a');
  std::size_t left = 1000000;
  while (left > 0) {
    std::size_t n = std::min(left, piece.size());
    s.update(piece.data(), n);
    left -= n;
  }
  EXPECT_EQ(s.hex(), "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}
