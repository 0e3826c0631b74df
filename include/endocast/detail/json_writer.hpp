#pragma once
// A small streaming JSON writer (objects, arrays, strings, numbers) for reports and ground
// truth. Numbers are written with the shortest round-trip form; NaN and infinities as null.

#include <cmath>
#include <string>
#include <type_traits>
#include <vector>

#include <glm/vec3.hpp>

#include "text.hpp"

namespace endocast::detail {

class JsonWriter {
public:
  void object_begin() { value_prefix(); out_ += '{'; first_.push_back(true); }
  void object_end() { close('}'); }
  void array_begin() { value_prefix(); out_ += '['; first_.push_back(true); }
  void array_end() { close(']'); }
  void key(const std::string& k) {
    separator();
    quote(k);
    out_ += ':';
    after_key_ = true;
  }
  void string(const std::string& s) { value_prefix(); quote(s); }
  void number(double v) {
    value_prefix();
    out_ += std::isfinite(v) ? format_double(v) : std::string("null");
  }
  void boolean(bool b) { value_prefix(); out_ += b ? "true" : "false"; }
  void null() { value_prefix(); out_ += "null"; }
  /// An array of objects under key `k`, one per element of `items`, each filled by
  /// `fields(element)`.
  template <class Items, class Fields>
  void objects(const std::string& k, const Items& items, Fields&& fields) {
    key(k);
    array_begin();
    for (const auto& item : items) {
      object_begin();
      fields(item);
      object_end();
    }
    array_end();
  }
  /// A 3-vector as an array of three numbers.
  template <class T, glm::qualifier Q>
  void vector(const glm::vec<3, T, Q>& v) {
    array_begin();
    number(static_cast<double>(v.x));
    number(static_cast<double>(v.y));
    number(static_cast<double>(v.z));
    array_end();
  }
  /// A key and its 3-vector.
  template <class T, glm::qualifier Q>
  void field(const std::string& k, const glm::vec<3, T, Q>& v) {
    key(k);
    vector(v);
  }
  /// A key and its value: a bool as true/false, any other number as number(), text as string().
  template <class V>
  void field(const std::string& k, const V& v) {
    key(k);
    if constexpr (std::is_same_v<V, bool>) boolean(v);
    else if constexpr (std::is_arithmetic_v<V>) number(static_cast<double>(v));
    else string(v);
  }
  [[nodiscard]] const std::string& str() const noexcept { return out_; }

private:
  void separator() {
    if (!first_.empty()) {
      if (!first_.back()) out_ += ',';
      first_.back() = false;
    }
  }
  void value_prefix() {
    if (after_key_) {
      after_key_ = false;
      return;
    }
    separator();
  }
  void close(char c) {
    first_.pop_back();
    out_ += c;
  }
  void quote(const std::string& s) {
    out_ += '"';
    for (const char ch : s) {
      const auto c = static_cast<unsigned char>(ch);
      if (c == '"' || c == '\\') out_ += '\\', out_ += ch;
      else if (c == '\n') out_ += "\\n";
      else if (c < 0x20) {
        const char* hex = "0123456789abcdef";
        out_ += "\\u00";
        out_ += hex[c >> 4];
        out_ += hex[c & 15];
      } else out_ += ch;
    }
    out_ += '"';
  }
  std::string out_;
  std::vector<bool> first_;
  bool after_key_ = false;
};

}  // namespace endocast::detail
