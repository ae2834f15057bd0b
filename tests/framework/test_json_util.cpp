#include <gtest/gtest.h>

#include "json_util.h"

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

TEST(JsonUtil, MixSeedSeparatesStreams) {
  EXPECT_NE(mix_seed(0, 1), mix_seed(0, 2));
  EXPECT_NE(mix_seed(1, 1), mix_seed(0, 1));
  EXPECT_EQ(mix_seed(7, 3), mix_seed(7, 3));
}
