#include "colmap_ext/reporting/json_writer.h"

#include <cmath>
#include <limits>
#include <stdexcept>

#include <gtest/gtest.h>

namespace colmap_ext {
namespace {

TEST(JsonWriter, NestedObjectsAndArrays) {
  JsonWriter json;
  json.BeginObject()
      .Field("images", size_t{40})
      .Field("ok", true)
      .Key("clusters")
      .BeginArray()
      .BeginObject().Field("index", 0).Field("error", 0.25).EndObject()
      .BeginObject().EndObject()
      .Value(-3)
      .EndArray()
      .Field("name", "a")
      .EndObject();
  EXPECT_EQ(json.Text(),
            "{\"images\":40,\"ok\":true,\"clusters\":[{\"index\":0,\"error\":"
            "0.25},{},-3],\"name\":\"a\"}\n");
}

TEST(JsonWriter, EscapesStringsAndWritesShortestDoubles) {
  JsonWriter json;
  json.BeginArray()
      .Value("a\"b\\c\nd\x01")
      .Value(0.1)
      .Value(1e-7)
      .Value(std::numeric_limits<double>::quiet_NaN())
      .Value(-std::numeric_limits<double>::infinity())
      .EndArray();
  EXPECT_EQ(json.Text(), "[\"a\\\"b\\\\c\\nd\\u0001\",0.1,1e-07,null,null]\n");
}

TEST(JsonWriter, RefusesMalformedDocuments) {
  {
    JsonWriter json;
    json.BeginObject();
    EXPECT_THROW(json.Value(1), std::logic_error);  // no key
    EXPECT_THROW(json.Text(), std::logic_error);    // unclosed
  }
  {
    JsonWriter json;
    EXPECT_THROW(json.Key("a"), std::logic_error);
    EXPECT_THROW(json.EndArray(), std::logic_error);
  }
  {
    JsonWriter json;
    json.BeginObject().Key("a");
    EXPECT_THROW(json.EndObject(), std::logic_error);  // key without a value
  }
}

}  // namespace
}  // namespace colmap_ext
