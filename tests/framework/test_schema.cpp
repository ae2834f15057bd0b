#include <gtest/gtest.h>

#include "core/schema.h"

using namespace priorlab;

namespace {
const char* kSchema = R"({
  "type": "object", "additionalProperties": false, "required": ["name"],
  "properties": {
    "name": {"type": "string"},
    "lr": {"type": "number", "exclusiveMinimum": 0, "default": 0.0003},
    "mode": {"type": "string", "enum": ["a", "b"], "default": "a"},
    "net": {"type": "object", "properties": {"width": {"type": "integer", "minimum": 1, "default": 64}}},
    "list": {"type": "array", "items": {"type": "integer"}}
  }})";
}

TEST(Schema, ValidDocumentHasNoErrors) {
  Schema s = Schema::parse(kSchema, "test");
  EXPECT_TRUE(s.validate(json::parse(R"({"name": "x", "lr": 0.1})")).empty());
}

TEST(Schema, ErrorsPointAtTheOffendingValue) {
  Schema s = Schema::parse(kSchema, "test");
  auto e = s.validate(json::parse(R"({"name": "x", "lr": "fast"})"));
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].pointer, "/lr");
  EXPECT_EQ(e[0].message, "expected number, got string \"fast\"");

  e = s.validate(json::parse(R"({"name": "x", "list": [1, "two"]})"));
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].pointer, "/list/1");

  e = s.validate(json::parse(R"({"name": "x", "net": {"width": 0}})"));
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].pointer, "/net/width");
  EXPECT_NE(e[0].message.find("greater than or equal to 1"), std::string::npos) << e[0].message;
}

TEST(Schema, UnknownPropertiesAreNamedWithASuggestion) {
  Schema s = Schema::parse(kSchema, "test");
  auto e = s.validate(json::parse(R"({"name": "x", "lrr": 0.1})"));
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].pointer, "/lrr");
  EXPECT_EQ(e[0].message, "unknown property 'lrr' (did you mean 'lr'?)");
}

TEST(Schema, MissingRequiredAndEnum) {
  Schema s = Schema::parse(kSchema, "test");
  auto e = s.validate(json::parse(R"({"mode": "c"})"));
  ASSERT_EQ(e.size(), 2u);
  bool missing = false, bad_enum = false;
  for (const auto& x : e) {
    missing |= x.pointer == "" && x.message == "missing required property 'name'";
    bad_enum |= x.pointer == "/mode" && x.message == "\"c\" is not one of [\"a\",\"b\"]";
  }
  EXPECT_TRUE(missing);
  EXPECT_TRUE(bad_enum);
}

TEST(Schema, DefaultsFillInWithoutOverwriting) {
  Schema s = Schema::parse(kSchema, "test");
  json out = s.with_defaults(json::parse(R"({"name": "x", "lr": 0.5})"));
  EXPECT_EQ(out["lr"], 0.5);
  EXPECT_EQ(out["mode"], "a");
  EXPECT_EQ(out["net"]["width"], 64);
}

TEST(Schema, BadSchemaTextIsAUserError) { EXPECT_THROW(Schema::parse("{nope", "origin"), UserError); }
