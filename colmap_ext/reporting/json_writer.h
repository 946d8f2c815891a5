// A small writer of JSON text for the commands' machine-readable summaries
// (summary.json): objects, arrays, strings, numbers and booleans, written in
// the order given. Doubles are written in their shortest exact form, so the
// same figures give the same text; NaN and infinities become null.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace colmap_ext {

class JsonWriter {
 public:
  JsonWriter& BeginObject();
  JsonWriter& EndObject();
  JsonWriter& BeginArray();
  JsonWriter& EndArray();
  // The key of the next value; only inside an object.
  JsonWriter& Key(const std::string& key);

  JsonWriter& Value(const std::string& value);
  JsonWriter& Value(const char* value) { return Value(std::string(value)); }
  JsonWriter& Value(bool value);
  JsonWriter& Value(double value);
  JsonWriter& Value(int64_t value);
  JsonWriter& Value(int value) { return Value(static_cast<int64_t>(value)); }
  JsonWriter& Value(size_t value) { return Value(static_cast<int64_t>(value)); }

  // Shorthand for Key(key).Value(value).
  template <typename T>
  JsonWriter& Field(const std::string& key, const T& value) {
    return Key(key).Value(value);
  }

  // The document; throws if an object or array is still open.
  std::string Text() const;

 private:
  void BeforeValue();

  struct Level {
    bool is_object = false;
    bool empty = true;
    bool has_key = false;
  };
  std::string text_;
  std::vector<Level> levels_;
};

}  // namespace colmap_ext
