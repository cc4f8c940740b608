#pragma once
/// @file json_reader.h
/// Reading JSON documents into structs with precise issues: every wrong type, non-finite number,
/// missing required member and unknown member is reported with its JSON pointer and what is
/// allowed. Shared by the codecs of the scenario document and of the study document.

#include <algorithm>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include "engine/format.h"
#include "engine/scenario/scenario.h"

namespace nonholo {

using Issues = std::vector<ScenarioIssue>;

/// "a, b, c".
std::string Join(const std::vector<std::string>& names);

/// Reads one JSON value into a field of the matching C++ type, reporting type errors.
class ValueReader {
 public:
  explicit ValueReader(Issues* issues) : issues_(issues) {}

  void Fail(const std::string& pointer, std::string message) const {
    issues_->push_back({pointer, std::move(message)});
  }

  bool Read(const nlohmann::json& v, const std::string& pointer, double* out) const {
    if (!v.is_number()) return WrongType(v, pointer, "a number");
    const double x = v.get<double>();
    if (!std::isfinite(x)) {
      Fail(pointer, "must be a finite number");
      return false;
    }
    *out = x;
    return true;
  }

  bool Read(const nlohmann::json& v, const std::string& pointer, std::vector<double>* out) const {
    if (!v.is_array()) return WrongType(v, pointer, "an array of numbers");
    std::vector<double> values(v.size());
    bool ok = true;
    for (std::size_t i = 0; i < v.size(); ++i) {
      ok = Read(v[i], pointer + "/" + std::to_string(i), &values[i]) && ok;
    }
    if (ok) *out = std::move(values);
    return ok;
  }

  bool Read(const nlohmann::json& v, const std::string& pointer, std::string* out) const {
    if (!v.is_string()) return WrongType(v, pointer, "a string");
    *out = v.get<std::string>();
    return true;
  }

  /// A string of at most `max_chars` characters (Unicode code points).
  bool ReadText(const nlohmann::json& v, const std::string& pointer, std::string* out,
                std::size_t max_chars) const;

  bool Read(const nlohmann::json& v, const std::string& pointer, bool* out) const {
    if (!v.is_boolean()) return WrongType(v, pointer, "true or false");
    *out = v.get<bool>();
    return true;
  }

  /// Reads a name of ModelKnowledge ("nominal", "exact"); defined with the scenario codec.
  bool Read(const nlohmann::json& v, const std::string& pointer, ModelKnowledge* out) const;

  /// Reads a whole number in [min, max] (a JSON integer, or a number with no fractional part).
  bool ReadInteger(const nlohmann::json& v, const std::string& pointer, std::int64_t min,
                   std::int64_t max, std::int64_t* out) const;

  Issues* issues() const { return issues_; }

 private:
  bool WrongType(const nlohmann::json& v, const std::string& pointer,
                 std::string_view expected) const {
    Fail(pointer, "must be " + std::string(expected) + " (got " + v.type_name() + ")");
    return false;
  }

  Issues* issues_;
};

/// Walks one JSON object: reads its members by name, remembers which names are allowed and
/// finally reports the members that were never asked for.
class ObjectReader {
 public:
  /// Reports `value` not being an object (then nothing is read).
  ObjectReader(const nlohmann::json& value, std::string pointer, Issues* issues)
      : object_(value.is_object() ? &value : nullptr),
        pointer_(std::move(pointer)),
        values_(issues) {
    if (!object_) {
      values_.Fail(pointer_, std::string("must be an object (got ") + value.type_name() + ")");
    }
  }

  bool valid() const { return object_ != nullptr; }
  std::string Pointer(std::string_view key) const { return pointer_ + "/" + EscapeToken(key); }
  const ValueReader& values() const { return values_; }

  /// The member `key` (now an allowed name), or null when it is absent; a missing required
  /// member is reported, with `hint` saying what it may be.
  const nlohmann::json* Get(std::string_view key, bool required = false,
                            std::string_view hint = {}) {
    allowed_.emplace_back(key);
    if (!object_) return nullptr;
    const auto it = object_->find(key);
    if (it != object_->end()) return &*it;
    if (required) {
      values_.Fail(Pointer(key),
                   "required field is missing" + (hint.empty() ? "" : "; " + std::string(hint)));
    }
    return nullptr;
  }

  /// Reads member `key` into `out` if present; returns whether it was present and valid.
  template <class T>
  bool Read(std::string_view key, T* out, bool required = false, std::string_view hint = {}) {
    const nlohmann::json* v = Get(key, required, hint);
    return v && values_.Read(*v, Pointer(key), out);
  }

  /// Reads the string member `key` of at most `max_chars` characters into `out` if present.
  bool ReadText(std::string_view key, std::string* out, std::size_t max_chars) {
    const nlohmann::json* v = Get(key);
    return v && values_.ReadText(*v, Pointer(key), out, max_chars);
  }

  /// Reads the fields of a table (entries with a `name` and a pointer-to-member `member`, a
  /// std::variant of them) into `out`.
  template <class Table, class T>
  void ReadFields(const Table& fields, T* out) {
    for (const auto& f : fields) {
      std::visit([&](auto member) { Read(f.name, &(out->*member)); }, f.member);
    }
  }

  /// Reads the object member `key` with `fn(ObjectReader&)`, then reports its unknown members
  /// (unless `fn` gave up on it). A missing required member is reported.
  template <class Fn>
  void Object(std::string_view key, bool required, Fn fn) {
    const nlohmann::json* v = Get(key, required);
    if (!v) return;
    ObjectReader sub(*v, Pointer(key), values_.issues());
    if (!sub.valid()) return;
    fn(sub);
    sub.RejectUnknown();
  }

  /// Stops the check for unknown members (when the allowed names cannot be known).
  void GiveUp() { gave_up_ = true; }
  /// Words appended to the unknown-field message, e.g. " for reference type 'circle'".
  void set_context(std::string context) { context_ = std::move(context); }

  void RejectUnknown() const {
    if (!object_ || gave_up_) return;
    for (const auto& [key, value] : object_->items()) {
      if (std::find(allowed_.begin(), allowed_.end(), key) != allowed_.end()) continue;
      values_.Fail(Pointer(key),
                   "unknown field '" + key + "'" + context_ + "; allowed: " + Join(allowed_));
    }
  }

 private:
  const nlohmann::json* object_;
  std::string pointer_;
  ValueReader values_;
  std::vector<std::string> allowed_;
  std::string context_;
  bool gave_up_ = false;
};

}  // namespace nonholo
