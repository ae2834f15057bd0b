// The SDK's parameter table (priorlab/parameters.h): the schema, the defaults and the binding
// that come from one declared table, against hand-written expectations.
#include <gtest/gtest.h>

#include "core/schema.h"
#include "priorlab/parameters.h"
#include "priorlab/schema_defaults.h"

using namespace priorlab;
using nlohmann::json;

namespace {

struct Knobs {
  double gap_s, scale;
  int steps;
  bool gui;
  std::string reward, dir;
};

Parameters<Knobs> knobs() {
  Parameters<Knobs> p("knobs");
  p.number("gap_s", &Knobs::gap_s, 1.5, Range::between(0, 10), "s of gap");
  p.number("scale", &Knobs::scale, 100, Range::above(0), "a scale");
  p.integer("steps", &Knobs::steps, 3, Range::at_least(1), "steps held");
  p.boolean("gui", &Knobs::gui, false, "watch");
  p.choice("reward", &Knobs::reward, "sparse", {"sparse", "shaped"}, "the reward");
  p.text("dir", &Knobs::dir, "", "a folder");
  return p;
}

std::string reason(const json& config) {
  try {
    knobs().bind(config);
  } catch (const UserError& e) {
    return e.what();
  }
  return "accepted";
}

}  // namespace

TEST(Parameters, TheSchemaIsTheTable) {
  const json s = knobs().schema("knobs", "what it is");
  EXPECT_EQ(s["title"], "knobs");
  EXPECT_EQ(s["additionalProperties"], false);
  EXPECT_EQ(s["properties"]["gap_s"], json::parse(R"({"type": "number", "default": 1.5, "minimum": 0,
                                                     "maximum": 10, "description": "s of gap"})"));
  // A default keeps its JSON type (a block completed with it is hashed into stage keys).
  EXPECT_TRUE(s["properties"]["scale"]["default"].is_number_integer());
  EXPECT_TRUE(s["properties"]["gap_s"]["default"].is_number_float());
  EXPECT_EQ(s["properties"]["scale"]["exclusiveMinimum"], 0);
  EXPECT_EQ(s["properties"]["reward"]["enum"], json({"sparse", "shaped"}));
  // The host's validation and defaults work on it as on a hand-written schema.
  const Schema compiled = Schema::from_json(s, "knobs");
  EXPECT_TRUE(compiled.validate(json{{"gap_s", 2.0}}).empty());
  EXPECT_FALSE(compiled.validate(json{{"gap_s", 11.0}}).empty());
  EXPECT_FALSE(compiled.validate(json{{"sed", 1}}).empty());
  EXPECT_EQ(with_schema_defaults(s, json::object()),
            json::parse(
                R"({"gap_s": 1.5, "scale": 100, "steps": 3, "gui": false, "reward": "sparse", "dir": ""})"));
}

TEST(Parameters, BindReadsEachFieldAndFallsBackToItsDefault) {
  const Knobs d = knobs().defaults();
  EXPECT_EQ(d.gap_s, 1.5);
  EXPECT_EQ(d.scale, 100.0);
  EXPECT_EQ(d.steps, 3);
  EXPECT_EQ(d.reward, "sparse");
  const Knobs k = knobs().bind(json{{"gap_s", 2.5}, {"steps", 7}, {"reward", "shaped"}, {"gui", true}});
  EXPECT_EQ(k.gap_s, 2.5);
  EXPECT_EQ(k.steps, 7);
  EXPECT_EQ(k.reward, "shaped");
  EXPECT_TRUE(k.gui);
  EXPECT_EQ(k.scale, 100.0);  // absent: its default
  EXPECT_EQ(knobs().bind(json()).gap_s, 1.5);
}

TEST(Parameters, BindRefusesWhatTheSchemaRefusesNamingTheKey) {
  EXPECT_EQ(reason(json{{"gap_s", 11}}), "knobs: gap_s must be >= 0, <= 10, not 11");
  EXPECT_EQ(reason(json{{"scale", 0}}), "knobs: scale must be > 0, not 0");
  EXPECT_EQ(reason(json{{"gap_s", "wide"}}), "knobs: gap_s must be a number, not \"wide\"");
  EXPECT_EQ(reason(json{{"steps", 1.5}}), "knobs: steps must be an integer, not 1.5");
  EXPECT_EQ(reason(json{{"gui", 1}}), "knobs: gui must be true or false, not 1");
  EXPECT_EQ(reason(json{{"reward", "dense"}}),
            "knobs: reward must be one of [\"sparse\",\"shaped\"], not \"dense\"");
  EXPECT_EQ(reason(json{{"sed", 1}}), "knobs: sed is not a parameter");
  EXPECT_EQ(reason(json::array()), "knobs: config must be an object, not []");
  EXPECT_EQ(reason(json{{"steps", 4}}), "accepted");
}

TEST(Parameters, ADeclarationMistakeIsFoundWhenTheTableIsBuilt) {
  Parameters<Knobs> p("knobs");
  p.number("gap_s", &Knobs::gap_s, 1.0, Range::between(0, 10), "s");
  EXPECT_THROW(p.number("gap_s", &Knobs::gap_s, 1.0, Range::between(0, 10), "twice"), UserError);
  EXPECT_THROW(p.number("scale", &Knobs::scale, -1.0, Range::at_least(0), "a default out of its range"),
               UserError);
}

// The rows the priors and regularisers declare: an interval open at its top (Adam's beta1 in
// [0, 1)), a number that may be null (its component derives it then), and an annotation for
// the host's readers of schemas.
struct Fit {
  double beta1;
  std::optional<double> target;
  std::string precision;
};

TEST(Parameters, OpenTopsNullableNumbersAndAnnotations) {
  Parameters<Fit> p("fit");
  p.number("beta1", &Fit::beta1, 0.9, Range::at_least_below(0, 1), "Adam beta1");
  p.optional_number("target", &Fit::target, Range::at_least(-10), "a target; null: derived");
  p.choice("precision", &Fit::precision, "fp32", {"fp32", "bf16"}, "arithmetic")
      .annotate("x-priorlab-keyed-when-set", true);
  const json s = p.schema("fit");
  EXPECT_EQ(s["properties"]["beta1"]["minimum"], 0);
  EXPECT_EQ(s["properties"]["beta1"]["exclusiveMaximum"], 1);
  EXPECT_FALSE(s["properties"]["beta1"].contains("maximum"));
  EXPECT_EQ(s["properties"]["target"]["type"], json({"number", "null"}));
  EXPECT_TRUE(s["properties"]["target"]["default"].is_null());
  EXPECT_EQ(s["properties"]["precision"]["x-priorlab-keyed-when-set"], true);
  const Schema compiled = Schema::from_json(s, "fit");
  EXPECT_FALSE(compiled.validate(json{{"beta1", 1.0}}).empty());
  EXPECT_TRUE(compiled.validate(json{{"target", nullptr}}).empty());

  const Fit defaults = p.bind(json::object());
  EXPECT_DOUBLE_EQ(defaults.beta1, 0.9);
  EXPECT_FALSE(defaults.target.has_value());
  EXPECT_EQ(p.bind(json{{"target", -3.5}}).target, std::optional<double>(-3.5));
  auto refused = [&](const json& config) {
    try {
      p.bind(config);
    } catch (const UserError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(refused(json{{"beta1", 1}}), "fit: beta1 must be >= 0, < 1, not 1");
  EXPECT_EQ(refused(json{{"target", "low"}}), "fit: target must be a number or null, not \"low\"");
  EXPECT_EQ(refused(json{{"target", -11}}), "fit: target must be >= -10, not -11");
  Parameters<Fit> empty("fit");
  EXPECT_THROW(empty.annotate("x-priorlab-keyed-when-set", true), UserError);
}
