#include "colmap_ext/reporting/json_writer.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace colmap_ext {
namespace {

std::string Quoted(const std::string& value) {
  std::string out = "\"";
  for (const char c : value) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      case '\r': out += "\\r"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char escaped[8];
          std::snprintf(escaped, sizeof(escaped), "\\u%04x", c);
          out += escaped;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

}  // namespace

void JsonWriter::BeforeValue() {
  if (levels_.empty()) {
    if (!text_.empty()) throw std::logic_error("JSON: a second top-level value");
    return;
  }
  Level& level = levels_.back();
  if (level.is_object) {
    if (!level.has_key) throw std::logic_error("JSON: a value without a key");
    level.has_key = false;
    return;
  }
  if (!level.empty) text_ += ",";
  level.empty = false;
}

JsonWriter& JsonWriter::Key(const std::string& key) {
  if (levels_.empty() || !levels_.back().is_object || levels_.back().has_key) {
    throw std::logic_error("JSON: a key outside an object, or two keys");
  }
  Level& level = levels_.back();
  if (!level.empty) text_ += ",";
  level.empty = false;
  level.has_key = true;
  text_ += Quoted(key) + ":";
  return *this;
}

JsonWriter& JsonWriter::BeginObject() {
  BeforeValue();
  text_ += "{";
  levels_.push_back({true});
  return *this;
}

JsonWriter& JsonWriter::EndObject() {
  if (levels_.empty() || !levels_.back().is_object || levels_.back().has_key) {
    throw std::logic_error("JSON: EndObject without an open object");
  }
  levels_.pop_back();
  text_ += "}";
  return *this;
}

JsonWriter& JsonWriter::BeginArray() {
  BeforeValue();
  text_ += "[";
  levels_.push_back({false});
  return *this;
}

JsonWriter& JsonWriter::EndArray() {
  if (levels_.empty() || levels_.back().is_object) {
    throw std::logic_error("JSON: EndArray without an open array");
  }
  levels_.pop_back();
  text_ += "]";
  return *this;
}

JsonWriter& JsonWriter::Value(const std::string& value) {
  BeforeValue();
  text_ += Quoted(value);
  return *this;
}

JsonWriter& JsonWriter::Value(const bool value) {
  BeforeValue();
  text_ += value ? "true" : "false";
  return *this;
}

JsonWriter& JsonWriter::Value(const double value) {
  BeforeValue();
  if (!std::isfinite(value)) {
    text_ += "null";
    return *this;
  }
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  text_.append(buffer, result.ptr);
  return *this;
}

JsonWriter& JsonWriter::Value(const int64_t value) {
  BeforeValue();
  text_ += std::to_string(value);
  return *this;
}

std::string JsonWriter::Text() const {
  if (!levels_.empty()) throw std::logic_error("JSON: unclosed object or array");
  return text_ + "\n";
}

}  // namespace colmap_ext
