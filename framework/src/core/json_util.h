// Small JSON helpers shared by the host: files, dotted paths, merging, hashing.
#pragma once

#include <cstdint>
#include <exception>
#include <stdexcept>
#include <string>
#include <vector>
#include "core/host_seeds.h"
#include "priorlab/user_error.h"

#include <nlohmann/json.hpp>

namespace priorlab {

using nlohmann::json;

// Reads and parses a JSON file; throws UserError "FILE: reason" (with line and column).
json read_json_file(const std::string& path);
// Writes atomically (temporary file then rename) so a kill never leaves half a file.
void write_json_file(const std::string& path, const json& value, int indent = 2);
void write_text_file(const std::string& path, const std::string& text);
std::string read_text_file(const std::string& path);

// An exception's message in priorlab's form: a std::filesystem error ("filesystem error: cannot
// copy file: No space left on device [A] [B]") becomes "A: cannot copy file (to B): No space left
// on device", the file first, like every other message; anything else is its what().
std::string error_text(const std::exception& e);

// "train.agent.lr" -> "/train/agent/lr"
std::string dotted_to_pointer(const std::string& dotted);
// Sets value at a dotted path, creating objects on the way; throws UserError when a step of the
// path is not an object.
void set_dotted(json& doc, const std::string& dotted, const json& value);
// nullptr when absent.
const json* find_dotted(const json& doc, const std::string& dotted);

// Objects merge key by key (recursively); anything else in `over` replaces what is in `base`.
void deep_merge(json& base, const json& over);

// "2000" -> 2000, "true" -> true, "[1,2]" -> [1,2], "value_penalty" -> "value_penalty".
json parse_cli_value(const std::string& text);

// Stable content hash of a JSON value (keys are sorted by nlohmann::json): 16 hex digits.
std::string stable_hash(const json& value);
std::uint64_t fnv1a64(const std::string& bytes, std::uint64_t seed = 0xcbf29ce484222325ULL);

// Number formatting that is identical on every run and machine: shortest round-trip form.
std::string format_number(double value);

}  // namespace priorlab
