#pragma once
// A small strict JSON reader (RFC 8259) for the files endocast itself writes and users edit: a
// camera, findings. Bounded: at most 64 levels of nesting and the length of the text given; a
// malformed text is an `Error` naming the file and the byte where it went wrong.

#include <charconv>
#include <cmath>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "../error.hpp"

namespace endocast::detail {

/// One JSON value. Numbers are doubles; object keys are unique (a repeated key is an error:
/// which one was meant cannot be told).
struct JsonValue {
  enum class Kind : std::uint8_t { Null, Boolean, Number, String, Array, Object };
  Kind kind = Kind::Null;
  bool boolean = false;
  double number = 0;
  std::string string;
  std::vector<JsonValue> array;
  std::map<std::string, JsonValue> object;

  /// The member `key` of an object, or nullptr when absent (or when this is no object).
  [[nodiscard]] const JsonValue* find(const std::string& key) const {
    if (kind != Kind::Object) return nullptr;
    const auto it = object.find(key);
    return it == object.end() ? nullptr : &it->second;
  }
};

class JsonReader {
public:
  JsonReader(std::string_view text, std::string file) : text_(text), file_(std::move(file)) {}

  /// The one value the whole text holds (whitespace around it allowed).
  JsonValue document() {
    JsonValue v = value(0);
    skip_space();
    if (at_ != text_.size()) fail("text after the JSON value");
    return v;
  }

private:
  static constexpr int max_depth = 64;

  [[noreturn]] void fail(const std::string& what) const {
    throw Error(file_, "JSON: " + what + " at byte " + std::to_string(at_));
  }
  void skip_space() {
    while (at_ < text_.size() && (text_[at_] == ' ' || text_[at_] == '\t' || text_[at_] == '\n' || text_[at_] == '\r')) ++at_;
  }
  bool take(std::string_view word) {
    if (text_.substr(at_, word.size()) != word) return false;
    at_ += word.size();
    return true;
  }
  // The comma-separated elements of an object or an array after its opening character, up to and
  // past `close`, each read by `element()`; `what` names the container in the error.
  template <class Element>
  void elements(char close, const char* what, Element&& element) {
    ++at_;
    skip_space();
    if (at_ < text_.size() && text_[at_] == close) {
      ++at_;
      return;
    }
    for (;;) {
      element();
      skip_space();
      if (at_ < text_.size() && text_[at_] == ',') {
        ++at_;
        continue;
      }
      if (at_ < text_.size() && text_[at_] == close) {
        ++at_;
        return;
      }
      fail(std::string("expected ',' or '") + close + "' in " + what);
    }
  }
  JsonValue value(int depth) {
    if (depth > max_depth) fail("nesting deeper than 64 levels");
    skip_space();
    if (at_ >= text_.size()) fail("unexpected end");
    JsonValue v;
    const char c = text_[at_];
    if (c == '{') {
      v.kind = JsonValue::Kind::Object;
      elements('}', "an object", [&] {
        skip_space();
        if (at_ >= text_.size() || text_[at_] != '"') fail("expected a quoted key");
        std::string k = string_literal();
        skip_space();
        if (at_ >= text_.size() || text_[at_] != ':') fail("expected ':' after a key");
        ++at_;
        if (v.object.count(k)) fail("the key \"" + k + "\" appears twice");
        v.object.emplace(std::move(k), value(depth + 1));
      });
      return v;
    }
    if (c == '[') {
      v.kind = JsonValue::Kind::Array;
      elements(']', "an array", [&] { v.array.push_back(value(depth + 1)); });
      return v;
    }
    if (c == '"') {
      v.kind = JsonValue::Kind::String;
      v.string = string_literal();
      return v;
    }
    if (take("true")) return v.kind = JsonValue::Kind::Boolean, v.boolean = true, v;
    if (take("false")) return v.kind = JsonValue::Kind::Boolean, v;
    if (take("null")) return v;
    if (c == '-' || (c >= '0' && c <= '9')) {
      // JSON's grammar: -? (0 | [1-9][0-9]*) (. [0-9]+)? ([eE] [+-]? [0-9]+)?
      const std::size_t start = at_;
      auto digits = [&] {
        const std::size_t from = at_;
        while (at_ < text_.size() && text_[at_] >= '0' && text_[at_] <= '9') ++at_;
        return at_ > from;
      };
      if (text_[at_] == '-') ++at_;
      if (at_ < text_.size() && text_[at_] == '0') ++at_;
      else if (!digits()) fail("a malformed number");
      if (at_ < text_.size() && text_[at_] == '.') {
        ++at_;
        if (!digits()) fail("a malformed number");
      }
      if (at_ < text_.size() && (text_[at_] == 'e' || text_[at_] == 'E')) {
        ++at_;
        if (at_ < text_.size() && (text_[at_] == '+' || text_[at_] == '-')) ++at_;
        if (!digits()) fail("a malformed number");
      }
      const auto [end, ec] = std::from_chars(text_.data() + start, text_.data() + at_, v.number);
      if (ec != std::errc() || end != text_.data() + at_ || !std::isfinite(v.number)) fail("a number beyond double's range");
      v.kind = JsonValue::Kind::Number;
      return v;
    }
    fail("unexpected character");
  }
  std::string string_literal() {
    ++at_;  // the opening quote
    std::string out;
    while (at_ < text_.size()) {
      const char c = text_[at_++];
      if (c == '"') return out;
      if (static_cast<unsigned char>(c) < 0x20) fail("a control character inside a string");
      if (c != '\\') {
        out += c;
        continue;
      }
      if (at_ >= text_.size()) break;
      const char e = text_[at_++];
      switch (e) {
        case '"': out += '"'; break;
        case '\\': out += '\\'; break;
        case '/': out += '/'; break;
        case 'b': out += '\b'; break;
        case 'f': out += '\f'; break;
        case 'n': out += '\n'; break;
        case 'r': out += '\r'; break;
        case 't': out += '\t'; break;
        case 'u': {
          unsigned code = hex4();
          if (code >= 0xd800 && code <= 0xdbff) {  // a surrogate pair
            if (!take("\\u")) fail("a lone surrogate in a string");
            const unsigned low = hex4();
            if (low < 0xdc00 || low > 0xdfff) fail("a lone surrogate in a string");
            code = 0x10000 + ((code - 0xd800) << 10) + (low - 0xdc00);
          } else if (code >= 0xdc00 && code <= 0xdfff) {
            fail("a lone surrogate in a string");
          }
          append_utf8(out, code);
          break;
        }
        default: fail("an unknown escape in a string");
      }
    }
    fail("a string without its closing quote");
  }
  unsigned hex4() {
    if (at_ + 4 > text_.size()) fail("a short \\u escape");
    unsigned v = 0;
    for (int i = 0; i < 4; ++i) {
      const char h = text_[at_++];
      v <<= 4;
      if (h >= '0' && h <= '9') v |= unsigned(h - '0');
      else if (h >= 'a' && h <= 'f') v |= unsigned(h - 'a' + 10);
      else if (h >= 'A' && h <= 'F') v |= unsigned(h - 'A' + 10);
      else fail("a malformed \\u escape");
    }
    return v;
  }
  static void append_utf8(std::string& out, unsigned code) {
    if (code < 0x80) {
      out += char(code);
    } else if (code < 0x800) {
      out += char(0xc0 | (code >> 6)), out += char(0x80 | (code & 0x3f));
    } else if (code < 0x10000) {
      out += char(0xe0 | (code >> 12)), out += char(0x80 | ((code >> 6) & 0x3f)), out += char(0x80 | (code & 0x3f));
    } else {
      out += char(0xf0 | (code >> 18)), out += char(0x80 | ((code >> 12) & 0x3f)), out += char(0x80 | ((code >> 6) & 0x3f));
      out += char(0x80 | (code & 0x3f));
    }
  }

  std::string_view text_;
  std::string file_;
  std::size_t at_ = 0;
};

/// Parses `text` as one JSON document; `file` names it in errors.
inline JsonValue parse_json(std::string_view text, const std::string& file) { return JsonReader(text, file).document(); }

}  // namespace endocast::detail
