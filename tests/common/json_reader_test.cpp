// JsonReader: every typed getter refuses a wrong value with a message that names the file and
// the whole JSON path of the field.
#include "srmpc/common/json_reader.h"

#include <cmath>
#include <functional>

#include <gtest/gtest.h>

#include "common/test_util.h"

#include "srmpc/common/error.h"

namespace srmpc {
namespace {

const nlohmann::json kDoc = nlohmann::json::parse(R"({
  "models": [{}, {}, {"scaler": {"variables": {"H": {"offset": 1.5, "scale": "x"}}}}],
  "n": 3, "big": 18446744073709551615, "neg": -2, "x": 0.25, "s": "text", "b": true,
  "names": ["a", 1], "obj": {"k": 1}, "arr": [1, 2]
})");

// `f` must throw a message starting "<file>: <path>: " and containing `what`.
void ExpectError(const std::function<void()>& f, const std::string& path, const std::string& what) {
  const std::string m = test::ErrorMessage(f);
  EXPECT_EQ(m.rfind("doc.json: " + path + ": ", 0), 0u) << m;
  EXPECT_NE(m.find(what), std::string::npos) << m;
}

TEST(CommonJsonReader, ReadsTypedFields) {
  const JsonReader r(kDoc, "doc.json");
  EXPECT_EQ(r.Int("n", 0, 10), 3);
  EXPECT_EQ(r.Integer("neg"), -2);
  EXPECT_EQ(r.Unsigned("big"), 18446744073709551615ull);
  EXPECT_EQ(r.FiniteNumber("x"), 0.25);
  EXPECT_EQ(r.Number("n"), 3.0);
  EXPECT_TRUE(std::isnan(JsonReader(nlohmann::json{{"v", nullptr}}, "doc.json").NumberOrNull("v")));
  EXPECT_EQ(r.String("s"), "text");
  EXPECT_TRUE(r.Bool("b"));
  EXPECT_EQ(r.Object("obj").Int("k"), 1);
  EXPECT_EQ(r.Array("arr").size(), 2u);
  EXPECT_EQ(r.Array("arr")[1].AsInteger(), 2);
  // Optional getters: the fallback only for an absent field.
  EXPECT_EQ(r.FiniteNumber("absent", 7.0), 7.0);
  EXPECT_EQ(r.String("absent", "d"), "d");
  EXPECT_FALSE(r.Bool("absent", false));
  EXPECT_EQ(r.Int("absent", 4, 0, 9), 4);
  EXPECT_FALSE(r.OptionalObject("absent").has_value());
  EXPECT_TRUE(r.OptionalArray("arr").has_value());
}

TEST(CommonJsonReader, ErrorsNameFileAndPath) {
  const JsonReader r(kDoc, "doc.json");
  const JsonReader h = r.Array("models")[2].Object("scaler").Object("variables").Object("H");
  EXPECT_EQ(h.Where(), "doc.json: models[2].scaler.variables.H");
  ExpectError([&] { h.FiniteNumber("scale"); }, "models[2].scaler.variables.H.scale",
              "must be a finite number (got \"x\")");
  ExpectError([&] { h.Number("scale"); }, "models[2].scaler.variables.H.scale", "a number");
  ExpectError([&] { h.FiniteNumber("count"); }, "models[2].scaler.variables.H.count", "is missing");
  ExpectError([&] { r.NumberOrNull("s"); }, "s", "must be a number or null");
  ExpectError([&] { r.NumberOrNull("absent"); }, "absent", "is missing");
  ExpectError([&] { r.Int("n", 5, 9); }, "n", "an integer in 5..9 (got 3)");
  ExpectError([&] { r.Int("x"); }, "x", "must be an integer");
  ExpectError([&] { r.Integer("big"); }, "big", "must be an integer");
  ExpectError([&] { r.Unsigned("neg"); }, "neg", "non-negative integer");
  ExpectError([&] { r.String("n"); }, "n", "must be a string");
  ExpectError([&] { r.Bool("s"); }, "s", "true or false");
  ExpectError([&] { r.Array("obj"); }, "obj", "must be an array");
  ExpectError([&] { r.Object("arr"); }, "arr", "must be an object");
  ExpectError([&] { r.Array("arr")[5]; }, "arr", "no element 5");
  ExpectError([&] { r.StringArray("names"); }, "names[1]", "must be a string");
  // Present with the wrong type is an error even where the field is optional.
  ExpectError([&] { r.FiniteNumber("s", 1.0); }, "s", "must be a finite number");
  ExpectError([&] { r.Int("x", 1, 0, 9); }, "x", "an integer in 0..9");
}

TEST(CommonJsonReader, NonFiniteValuesBuiltInMemoryAreRefused) {
  const nlohmann::json j = {{"v", std::nan("")}};
  ExpectError([&] { JsonReader(j, "doc.json").FiniteNumber("v"); }, "v", "finite number");
  EXPECT_TRUE(std::isnan(JsonReader(j, "doc.json").Number("v")));
}

TEST(CommonJsonReader, MembersCarryTheirPaths) {
  const JsonReader r(kDoc, "doc.json", "root");
  const auto members = r.Object("obj").Members();
  ASSERT_EQ(members.size(), 1u);
  EXPECT_EQ(members[0].first, "k");
  EXPECT_EQ(members[0].second.Where(), "doc.json: root.obj.k");
  ExpectError([&] { members[0].second.AsString(); }, "root.obj.k", "must be a string");
}

}  // namespace
}  // namespace srmpc
