#include "cli.hpp"

namespace graspeval::cli {

std::string Where(const std::string& file, long line, const std::string& field) {
  std::string out = file;
  if (line > 0) out += ":" + std::to_string(line);
  if (!field.empty()) out += (out.empty() ? "" : ": ") + std::string("field '") + field + "'";
  return out;
}

}  // namespace graspeval::cli
