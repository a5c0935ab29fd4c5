// JSON output of the command-line tool.
#pragma once

#include <nlohmann/json.hpp>

#include <string>

namespace graspeval::cli {

/// Serialises a document for output. Text that is not valid UTF-8 (a Latin-1
/// file name in a manifest, say) comes out as U+FFFD instead of failing the
/// whole write: nlohmann's default is to throw.
inline std::string DumpJson(const nlohmann::json& j, int indent = -1) {
  return j.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace graspeval::cli
