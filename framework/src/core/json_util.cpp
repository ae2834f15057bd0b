#include "core/json_util.h"

#include "priorlab/files.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <unistd.h>

namespace priorlab {

std::string read_text_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw UserError(path + ": cannot open: " + std::strerror(errno));
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

json read_json_file(const std::string& path) {
  std::string text = read_text_file(path);
  try {
    return json::parse(text);
  } catch (const json::parse_error& e) {
    // Turn the byte offset into line:column, which is what an editor shows.
    std::size_t line = 1, column = 1;
    for (std::size_t i = 0; i + 1 < e.byte && i < text.size(); ++i) {
      if (text[i] == '\n') {
        ++line;
        column = 1;
      } else {
        ++column;
      }
    }
    std::string what = e.what();
    auto pos = what.find("syntax error");
    if (pos != std::string::npos) what = what.substr(pos);
    throw UserError(path + ": not valid JSON at line " + std::to_string(line) + ", column " +
                    std::to_string(column) + ": " + what);
  }
}

std::string error_text(const std::exception& e) {
  const auto* fe = dynamic_cast<const std::filesystem::filesystem_error*>(&e);
  if (fe == nullptr || fe->path1().empty()) return e.what();
  // what() is "filesystem error: OPERATION: REASON [PATH1] [PATH2]".
  std::string what = fe->what(), operation = "failed";
  const std::string prefix = "filesystem error: ", reason = fe->code().message();
  if (what.rfind(prefix, 0) == 0) {
    const auto end = what.find(": " + reason, prefix.size());
    if (end != std::string::npos) operation = what.substr(prefix.size(), end - prefix.size());
  }
  return fe->path1().string() + ": " + operation +
         (fe->path2().empty() ? std::string() : " (to " + fe->path2().string() + ")") + ": " + reason;
}

void write_text_file(const std::string& path, const std::string& text) {
  // Whole or not at all: a full disk leaves the old file as it was (priorlab/files.h).
  files::write_file(path, text);
}

void write_json_file(const std::string& path, const json& value, int indent) {
  write_text_file(path, value.dump(indent) + "\n");
}

std::string dotted_to_pointer(const std::string& dotted) {
  std::string pointer;
  std::stringstream parts(dotted);
  std::string part;
  while (std::getline(parts, part, '.')) pointer += "/" + part;
  return pointer;
}

void set_dotted(json& doc, const std::string& dotted, const json& value) {
  if (dotted.empty()) throw UserError("empty override path");
  json* node = &doc;
  std::stringstream parts(dotted);
  std::string part;
  std::vector<std::string> keys;
  while (std::getline(parts, part, '.')) {
    if (part.empty()) throw UserError("override path '" + dotted + "' has an empty part");
    keys.push_back(part);
  }
  for (std::size_t i = 0; i < keys.size(); ++i) {
    if (node->is_string() && i > 0 && keys[i] != "name") {
      // A component block given as a bare name ("regulariser": "value_penalty") becomes an
      // object so that a field of it can be overridden.
      *node = json{{"name", node->get<std::string>()}};
    }
    if (node->is_null()) *node = json::object();
    if (!node->is_object())
      throw UserError("override '" + dotted + "': " + dotted_to_pointer(dotted) +
                      " passes through a value that is not an object");
    if (i + 1 == keys.size()) {
      (*node)[keys[i]] = value;
    } else {
      node = &(*node)[keys[i]];
    }
  }
}

const json* find_dotted(const json& doc, const std::string& dotted) {
  const json* node = &doc;
  std::stringstream parts(dotted);
  std::string part;
  while (std::getline(parts, part, '.')) {
    if (!node->is_object()) return nullptr;
    auto it = node->find(part);
    if (it == node->end()) return nullptr;
    node = &*it;
  }
  return node;
}

void deep_merge(json& base, const json& over) {
  if (base.is_object() && over.is_object()) {
    for (auto it = over.begin(); it != over.end(); ++it) {
      if (base.contains(it.key())) {
        deep_merge(base[it.key()], it.value());
      } else {
        base[it.key()] = it.value();
      }
    }
  } else {
    base = over;
  }
}

json parse_cli_value(const std::string& text) {
  try {
    return json::parse(text);
  } catch (const json::parse_error&) {
    return json(text);
  }
}

std::uint64_t fnv1a64(const std::string& bytes, std::uint64_t seed) {
  std::uint64_t h = seed;
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  return h;
}

std::string stable_hash(const json& value) {
  // FNV-1a over the canonical dump, then a SplitMix finaliser to spread the bits.
  std::uint64_t a = fnv1a64(value.dump());
  char out[17];
  std::snprintf(out, sizeof out, "%016llx", static_cast<unsigned long long>(mix_seed(a, 1)));
  return out;
}

std::string format_number(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  if (value == std::floor(value) && std::fabs(value) < 1e15) {
    char out[32];
    std::snprintf(out, sizeof out, "%.0f", value);
    return out;
  }
  char out[32];
  for (int precision = 6; precision <= 17; ++precision) {
    std::snprintf(out, sizeof out, "%.*g", precision, value);
    if (std::strtod(out, nullptr) == value) break;
  }
  return out;
}

}  // namespace priorlab
