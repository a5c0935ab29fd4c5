// Internal: the one strict JSON parser of every JSON file graspeval reads
// (intrinsics, gripper files, grasp lists, score inputs). Header-only, so the
// libraries and the command line share it.
#pragma once

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstddef>
#include <set>
#include <string>
#include <vector>

#include "graspeval/io_error.hpp"
#include "util/printable.hpp"

namespace graspeval::internal {

/// 1-based line of a 1-based byte position in `text` (nlohmann's parse_error::byte).
inline long JsonLineOfByte(const std::string& text, std::size_t byte) {
  long line = 1;
  const std::size_t end = std::min(byte > 0 ? byte - 1 : 0, text.size());
  for (std::size_t i = 0; i < end; ++i) line += text[i] == '\n';
  return line;
}

/// Parses `text`, read from `file`, strictly. Throws IoError:
/// - "FILE:LINE: malformed JSON: ..." on a syntax error;
/// - "FILE: malformed JSON: ..." on a number beyond double's range;
/// - "FILE: duplicate key 'K'" when a key repeats within one object (nlohmann
///   alone would keep the last one silently).
/// Which keys an object may hold is the caller's rule.
inline nlohmann::json ParseJsonStrict(const std::string& file, const std::string& text) {
  std::vector<std::set<std::string>> keys;  // one set per open object
  auto callback = [&](int /*depth*/, nlohmann::json::parse_event_t event, nlohmann::json& parsed) {
    using E = nlohmann::json::parse_event_t;
    if (event == E::object_start) {
      keys.emplace_back();
    } else if (event == E::object_end) {
      if (!keys.empty()) keys.pop_back();
    } else if (event == E::key && !keys.empty()) {
      const std::string key = parsed.get<std::string>();
      if (!keys.back().insert(key).second) throw IoError(file, "duplicate key '" + Printable(key) + "'");
    }
    return true;
  };
  try {
    return nlohmann::json::parse(text, callback);
  } catch (const nlohmann::json::parse_error& e) {
    std::string what = e.what();
    // Drop nlohmann's "[json.exception.parse_error.N] parse error at line L, column C: " prefix.
    const std::size_t colon = what.find(": ");
    if (what.rfind("[json.exception", 0) == 0 && colon != std::string::npos) what = what.substr(colon + 2);
    throw IoError(file, JsonLineOfByte(text, e.byte), {}, "malformed JSON: " + Printable(what));
  } catch (const nlohmann::json::exception& e) {  // e.g. a number beyond double's range
    throw IoError(file, "malformed JSON: " + Printable(e.what()));
  }
}

}  // namespace graspeval::internal
