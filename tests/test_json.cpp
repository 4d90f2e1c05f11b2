// tests/test_json.cpp -- the text layout of summary.json and report.json (host/json.hpp), pinned.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "calibrate_runner.hpp"
#include "json.hpp"

using cakeflow::JsonObject;

namespace {

JsonObject inner()
{
  JsonObject o;
  o.set("x", 0.1).set("n", 3).set("b", false).set("s", "q\"\\\n\t\x01z");
  o.set("v", std::vector<double>{1.0, NAN, -0.0, 1e-300, INFINITY});
  return o;
}

}  // namespace

// The layout the consumers read line by line: one top-level key per line, nested objects on one
// line, a list of objects one per line; 17 significant digits; NaN and inf as null; a key set again
// keeps its place; merge appends or replaces.
TEST(Json, LayoutOfTheHandWrittenDumperIsKept)
{
  JsonObject top;
  top.set("case", "/a/b.toml")
      .set("l", 12345678901234L)
      .set("d", 2.0 / 3.0)
      .set("nan", NAN)
      .set("inf", -INFINITY);
  top.set("t", true)
      .set("vl", std::vector<long>{1, -2})
      .set("vs", std::vector<std::string>{"a", "b"});
  const std::vector<JsonObject> list{inner(), JsonObject().set("empty", JsonObject())};
  top.set("inner", inner())
      .set("list", list)
      .set("elist", std::vector<JsonObject>{})
      .set("ev", std::vector<double>{});
  top.merge(JsonObject().set("d", 5.5).set("new", 1));
  top.set("nested", JsonObject().set("list", list).set("o", inner()));
  top.set("case", "replaced");
  const std::string in =
      R"({"x": 0.10000000000000001, "n": 3, "b": false, "s": "q\"\\\n\t\u0001z", "v": [1, null, -0, 1e-300, null]})";
  const std::string want =
      "{\n"
      "  \"case\": \"replaced\",\n"
      "  \"l\": 12345678901234,\n"
      "  \"d\": 5.5,\n"
      "  \"nan\": null,\n"
      "  \"inf\": null,\n"
      "  \"t\": true,\n"
      "  \"vl\": [1, -2],\n"
      "  \"vs\": [\"a\", \"b\"],\n"
      "  \"inner\": " +
      in +
      ",\n"
      "  \"list\": [\n    " +
      in +
      ",\n    {\"empty\": {}}\n  ],\n"
      "  \"elist\": [],\n"
      "  \"ev\": [],\n"
      "  \"new\": 1,\n"
      "  \"nested\": {\"list\": [\n    " +
      in + ",\n    {\"empty\": {}}\n  ], \"o\": " + in +
      "}\n"
      "}\n";
  EXPECT_EQ(top.dump(), want);
  EXPECT_EQ(inner().dump(0), in);
  EXPECT_EQ(JsonObject().dump(), "{\n}\n");
}

TEST(Json, NumberReadsBackWhatWasSet)
{
  JsonObject o;
  o.set("d", 2.0 / 3.0)
      .set("l", 7L)
      .set("nan", NAN)
      .set("inf", INFINITY)
      .set("t", true)
      .set("s", "1");
  EXPECT_EQ(o.number("d"), 2.0 / 3.0);
  EXPECT_EQ(o.number("l"), 7.0);
  EXPECT_TRUE(std::isnan(o.number("nan")));
  EXPECT_TRUE(std::isnan(o.number("inf")));  // written as null
  EXPECT_TRUE(std::isnan(o.number("t")));
  EXPECT_TRUE(std::isnan(o.number("s")));
  EXPECT_TRUE(std::isnan(o.number("absent")));
  EXPECT_TRUE(o.has("t"));
  EXPECT_FALSE(o.has("absent"));
}

// Every double survives the text exactly (the calibrate loop reads its children's summaries back).
TEST(Json, DoublesRoundTripThroughTheText)
{
  const std::vector<double> v{
      0.1, 1.0 / 3.0, 6.02214076e23, 5e-324, -1.7976931348623157e308, 123456789.123456789};
  JsonObject o;
  for (std::size_t i = 0; i < v.size(); ++i) o.set("k" + std::to_string(i), v[i]);
  const cakeflow::Json back = cakeflow::Json::parse(o.dump());
  for (std::size_t i = 0; i < v.size(); ++i)
    EXPECT_EQ(back.at("k" + std::to_string(i)).get<double>(), v[i]);
}

// calibrate reads its children's summary.json back: every number exactly as strtod reads its text
// (-0 keeps its sign), booleans as 1/0, nested objects flattened, strings, null and lists skipped.
TEST(Json, SummaryReadsBackExactly)
{
  JsonObject s;
  s.set("case", "a \"quoted\": 1 path").set("restitution", 0.1).set("zero", -0.0).set("steps", 42L);
  s.set("neg", -7L).set("settled", true).set("lubrication", false).set("missing", NAN);
  s.set("slab", std::vector<double>{1.5, 2.5}).set("inner", JsonObject().set("deep", 1.0 / 3.0));
  const std::string file = std::string(CAKEFLOW_TEST_OUT) + "/json_summary.json";
  std::filesystem::create_directories(CAKEFLOW_TEST_OUT);
  std::ofstream(file) << s.dump();
  const auto m = cakeflow::calib::read_summary(file);
  EXPECT_EQ(m.size(), 7u);
  EXPECT_EQ(m.at("restitution"), 0.1);
  EXPECT_EQ(m.at("zero"), 0.0);
  EXPECT_TRUE(std::signbit(m.at("zero")));
  EXPECT_EQ(m.at("steps"), 42.0);
  EXPECT_EQ(m.at("neg"), -7.0);
  EXPECT_EQ(m.at("settled"), 1.0);
  EXPECT_EQ(m.at("lubrication"), 0.0);
  EXPECT_EQ(m.at("deep"), 1.0 / 3.0);
  EXPECT_FALSE(m.count("missing"));
  EXPECT_FALSE(m.count("slab"));
  EXPECT_TRUE(cakeflow::calib::read_summary(file + ".absent").empty());
}
