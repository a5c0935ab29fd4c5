// Strict JSON reading helpers for the CLI: unknown and duplicate keys are
// errors, every error names the file and the field (and the line for syntax
// errors), numbers must be finite. Errors are cli::InputError (exit code 2).
#pragma once

#include <nlohmann/json.hpp>

#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "cli.hpp"
#include "util/strict_json.hpp"

namespace graspeval::cli::json {

/// Files larger than this are rejected before reading (no absurd allocations).
inline constexpr std::uintmax_t kMaxJsonFileBytes = 64u << 20;

/// Reads a whole file; InputError naming it if it cannot be read or is too big.
inline std::string ReadTextFile(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw InputError(Where(path) + ": cannot open file (missing or not a regular file)");
  }
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) throw InputError(Where(path) + ": cannot read file size");
  if (size > kMaxJsonFileBytes) {
    throw InputError(Where(path) + ": file too large (" + std::to_string(size) + " bytes)");
  }
  std::ifstream f(path, std::ios::binary);
  if (!f) throw InputError(Where(path) + ": cannot open file");
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

/// Parses `text` (from `file`) strictly: internal::ParseJsonStrict (syntax
/// errors carry the line, a key repeated within one object is an error).
inline nlohmann::json Parse(const std::string& file, const std::string& text) {
  return internal::ParseJsonStrict(file, text);
}

/// Reads one JSON object field by field. Every key read (or declared with
/// Allow) is known; Finish() rejects any other key, naming it. `path` is the
/// object's own field name ("" for the root, "contacts[1]", "ellipse").
class ObjectReader {
 public:
  ObjectReader(const nlohmann::json& object, std::string file, std::string path)
      : object_(object), file_(std::move(file)), path_(std::move(path)) {
    if (!object_.is_object()) Fail(path_, "expected a JSON object");
  }

  /// The full field name of `key` ("contacts[1].position").
  std::string Field(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

  /// Throws InputError "FILE: field 'F': message".
  [[noreturn]] void Fail(const std::string& field, const std::string& message) const {
    throw InputError(Where(file_, 0, field) + ": " + message);
  }
  [[noreturn]] void FailKey(const std::string& key, const std::string& message) const {
    Fail(Field(key), message);
  }

  /// Marks `key` as known and returns it, or null when absent.
  const nlohmann::json* Get(const std::string& key) {
    known_.insert(key);
    const auto it = object_.find(key);
    return it == object_.end() ? nullptr : &*it;
  }
  bool Has(const std::string& key) { return Get(key) != nullptr; }
  void Allow(const std::string& key) { known_.insert(key); }

  const nlohmann::json& Required(const std::string& key) {
    const nlohmann::json* j = Get(key);
    if (!j) FailKey(key, "required field missing");
    return *j;
  }

  double Number(const std::string& key) { return AsNumber(Required(key), Field(key)); }
  std::optional<double> OptionalNumber(const std::string& key) {
    const nlohmann::json* j = Get(key);
    if (!j) return std::nullopt;
    return AsNumber(*j, Field(key));
  }
  /// A number >= 0 (or > 0 when `strictly_positive`).
  double NonNegative(const std::string& key, bool strictly_positive = false) {
    return CheckSign(Number(key), key, strictly_positive);
  }
  std::optional<double> OptionalNonNegative(const std::string& key, bool strictly_positive = false) {
    const std::optional<double> v = OptionalNumber(key);
    if (v) CheckSign(*v, key, strictly_positive);
    return v;
  }
  /// An integer in [lo, hi].
  std::optional<long> OptionalInteger(const std::string& key, long lo, long hi) {
    const nlohmann::json* j = Get(key);
    if (!j) return std::nullopt;
    const double v = AsNumber(*j, Field(key));
    if (v != std::floor(v) || v < static_cast<double>(lo) || v > static_cast<double>(hi)) {
      FailKey(key, "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    }
    return static_cast<long>(v);
  }
  std::string String(const std::string& key) { return AsString(Required(key), Field(key)); }
  std::optional<std::string> OptionalString(const std::string& key) {
    const nlohmann::json* j = Get(key);
    if (!j) return std::nullopt;
    return AsString(*j, Field(key));
  }
  Eigen::Vector3d Vector3(const std::string& key) { return AsVector3(Required(key), Field(key)); }
  std::optional<Eigen::Vector3d> OptionalVector3(const std::string& key) {
    const nlohmann::json* j = Get(key);
    if (!j) return std::nullopt;
    return AsVector3(*j, Field(key));
  }
  /// A JSON array (possibly empty).
  const nlohmann::json& Array(const std::string& key) {
    const nlohmann::json& j = Required(key);
    if (!j.is_array()) FailKey(key, "expected an array");
    return j;
  }
  const nlohmann::json* OptionalArray(const std::string& key) {
    const nlohmann::json* j = Get(key);
    if (j && !j->is_array()) FailKey(key, "expected an array");
    return j;
  }

  /// Rejects keys that were never read or allowed.
  void Finish() const {
    for (auto it = object_.begin(); it != object_.end(); ++it) {
      if (!known_.count(it.key())) Fail(Field(it.key()), "unknown key");
    }
  }

  double AsNumber(const nlohmann::json& j, const std::string& field) const {
    if (!j.is_number()) Fail(field, "expected a number");
    const double v = j.get<double>();
    if (!std::isfinite(v)) Fail(field, "not a finite number");
    return v;
  }
  std::string AsString(const nlohmann::json& j, const std::string& field) const {
    if (!j.is_string()) Fail(field, "expected a string");
    return j.get<std::string>();
  }
  Eigen::Vector3d AsVector3(const nlohmann::json& j, const std::string& field) const {
    if (!j.is_array() || j.size() != 3) Fail(field, "expected an array of 3 numbers");
    Eigen::Vector3d v;
    for (int i = 0; i < 3; ++i) v[i] = AsNumber(j[i], field + "[" + std::to_string(i) + "]");
    return v;
  }

  const std::string& file() const { return file_; }

 private:
  double CheckSign(double v, const std::string& key, bool strictly_positive) const {
    if (v < 0.0 || (strictly_positive && v == 0.0)) {
      FailKey(key, std::string("must be ") + (strictly_positive ? "> 0" : ">= 0") + ", got " +
                       nlohmann::json(v).dump());
    }
    return v;
  }

  const nlohmann::json& object_;
  std::string file_;
  std::string path_;
  std::set<std::string> known_;
};

}  // namespace graspeval::cli::json
