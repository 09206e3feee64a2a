#include "srmpc/common/json_io.h"

#include <functional>

#include <gtest/gtest.h>

#include "common/test_util.h"
#include "srmpc/common/atomic_file.h"
#include "srmpc/common/error.h"

namespace srmpc {
namespace {

TEST(CommonJsonIo, SyntaxErrorsGiveLineAndColumn) {
  test::TempDir dir;
  WriteFileAtomically(dir / "bad.json", "{\n  \"a\": 1,\n  \"b\": ]\n}\n");
  const std::string m = test::ErrorMessage([&] { ReadJsonFile(dir / "bad.json"); });
  EXPECT_NE(m.find("bad.json:3:"), std::string::npos) << m;
}

TEST(CommonJsonIo, RoundTripAndSchemaChecks) {
  test::TempDir dir;
  nlohmann::json j = {{"schema", "srmpc.test"}, {"schema_version", 1}, {"x", 0.1}};
  WriteJsonFile(dir / "a.json", j);
  const auto back = ReadJsonFile(dir / "a.json");
  EXPECT_EQ(back["x"].get<double>(), 0.1);
  EXPECT_NO_THROW(CheckSchema(back, "srmpc.test", 1, "a.json"));
  EXPECT_NE(test::ErrorMessage([&] {
              CheckSchema(back, "srmpc.other", 1, "a.json");
            }).find("srmpc.other"),
            std::string::npos);
  j["schema_version"] = 7;
  EXPECT_NE(test::ErrorMessage([&] {
              CheckSchema(j, "srmpc.test", 1, "a.json");
            }).find("schema_version 7"),
            std::string::npos);
  EXPECT_NE(test::ErrorMessage([&] { ReadJsonFile(dir / "none.json"); }).find("none.json"),
            std::string::npos);
}

}  // namespace
}  // namespace srmpc
