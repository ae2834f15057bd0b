// The committed reference docs are what the schemas generate, and the run records the host
// writes satisfy their published schemas.
#include <gtest/gtest.h>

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
