// The JSON writer: numbers as the benchmarks need them, escaped strings, nested objects,
// and null for what could not be measured.
#include "util/json.h"

#include <gtest/gtest.h>

#include <cmath>

namespace navrl {
namespace {

TEST(Json, WritesNumbersStringsBooleansAndNestedObjectsInOrder) {
  JsonObject inner;
  inner.add("episodes", 200).add("goal_reached_rate", 0.935).add("time", std::nan(""));
  JsonObject j;
  j.add("count", 1234567890.0).add("name", "a \"quoted\"\\path\n").add("ok", true);
  j.add("easy", std::move(inner)).add("empty", JsonObject());
  EXPECT_EQ(j.text(),
            "{\n"
            "  \"count\": 1234567890,\n"
            "  \"name\": \"a \\\"quoted\\\"\\\\path\\n\",\n"
            "  \"ok\": true,\n"
            "  \"easy\": {\n"
            "    \"episodes\": 200,\n"
            "    \"goal_reached_rate\": 0.935,\n"
            "    \"time\": null\n"
            "  },\n"
            "  \"empty\": {}\n"
            "}\n");
}

TEST(Json, ArraysOfObjects) {
  JsonObject a, b;
  a.add("k", 1);
  b.add("k", 2);
  JsonObject j;
  j.add("items", std::vector<JsonObject>{a, b}).add("none", std::vector<JsonObject>{});
  EXPECT_EQ(j.text(),
            "{\n"
            "  \"items\": [\n"
            "    {\n"
            "      \"k\": 1\n"
            "    },\n"
            "    {\n"
            "      \"k\": 2\n"
            "    }\n"
            "  ],\n"
            "  \"none\": []\n"
            "}\n");
}

TEST(Json, ControlCharactersAreEscaped) {
  EXPECT_EQ(json_quote(std::string("a\x01"
                                   "b\tc")),
            "\"a\\u0001b\\tc\"");
}

}  // namespace
}  // namespace navrl
