// The committed reference docs are what the schemas generate, and the run records the host
// writes satisfy their published schemas.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "core/docs.h"
#include "core/json_util.h"
#include "experiment/manifest.h"
#include "host_fixture.h"

using namespace priorlab;

TEST(Docs, ManifestReferenceIsGeneratedFromTheSchema) {
  std::string committed =
      read_text_file(std::string(PRIORLAB_TEST_SOURCE_DIR) + "/docs/reference/manifest.md");
  EXPECT_EQ(committed, manifest_reference())
      << "regenerate: build/bin/priorlab docs manifest > docs/reference/manifest.md";
}

TEST(Docs, EveryLoadedComponentIsDocumentedAsItsSchemaSays) {
  PluginRegistry r;
  testkit::load_build_plugins(r);
  std::string committed =
      read_text_file(std::string(PRIORLAB_TEST_SOURCE_DIR) + "/docs/reference/components.md");
  std::string generated = components_reference(r);
  // Section by section, so that a build without some plugin families still checks the rest.
  for (const auto* c : r.components()) {
    std::string head = "\n### " + c->name + "\n";
    auto start = generated.find(head);
    ASSERT_NE(start, std::string::npos);
    auto end = generated.find("\n### ", start + 1);
    auto next_kind = generated.find("\n## ", start + 1);
    end = std::min(end, next_kind);
    std::string section = generated.substr(start, end == std::string::npos ? std::string::npos : end - start);
    EXPECT_NE(committed.find(section), std::string::npos)
        << c->name << " is out of date: build/bin/priorlab docs components > docs/reference/components.md";
  }
}

TEST(Docs, TheManifestSchemaIsTheEmbeddedOne) {
  EXPECT_EQ(json::parse(manifest_schema_text()),
            read_json_file(std::string(PRIORLAB_TEST_SOURCE_DIR) + "/schemas/manifest.schema.json"));
}

// Each in-tree plugin's README shows every component of its library with the table its schema
// declares (blocks "<!-- parameters KIND/NAME -->"), regenerated, never copied by hand.
TEST(Docs, PluginReadmesShowEachComponentsDeclaredParameters) {
  PluginRegistry r;
  testkit::load_build_plugins(r);
  const std::filesystem::path plugins = std::filesystem::path(PRIORLAB_TEST_SOURCE_DIR) / "plugins";
  int checked = 0;
  for (const auto* c : r.components()) {
    const std::filesystem::path readme = plugins / c->library / "README.md";
    if (!std::filesystem::exists(readme)) continue;  // a test plugin, not one of the tree's
    const std::string text = read_text_file(readme.string());
    const auto names = parameter_table_names(text);
    const std::string name = std::string(to_string(c->kind)) + "/" + c->name;
    EXPECT_NE(std::find(names.begin(), names.end(), name), names.end())
        << readme << " has no parameters block for " << name;
    EXPECT_EQ(with_parameter_tables(text, r, readme.string()), text)
        << readme << " is out of date: build/bin/priorlab docs readmes plugins/*/README.md";
    ++checked;
  }
  EXPECT_GE(checked, 10);
}

TEST(Docs, AParameterBlockNamesALoadedComponent) {
  PluginRegistry r;
  testkit::load_build_plugins(r);
  EXPECT_THROW(with_parameter_tables("<!-- parameters agent/no_such -->\n<!-- /parameters -->\n", r, "R.md"),
               UserError);
  EXPECT_THROW(with_parameter_tables("<!-- parameters agent/ppo -->\nno end\n", r, "R.md"), UserError);
  const std::string filled = with_parameter_tables(
      "before\n<!-- parameters agent/ppo -->\nstale\n<!-- /parameters -->\nafter\n", r, "R.md");
  EXPECT_EQ(filled.rfind("before\n<!-- parameters agent/ppo -->\n| key | type | default | meaning |", 0), 0u)
      << filled;
  EXPECT_NE(filled.find("\n<!-- /parameters -->\nafter\n"), std::string::npos) << filled;
  EXPECT_EQ(filled.find("stale"), std::string::npos);
}
