// Reading the QP JSON format of tests/data/qp (described in tests/data/README.md): a small
// hand-written file round-trips into the dense matrices (P mirrored from its upper triangle,
// null bounds as infinities), malformed files fail with the file and field named, and
// ScaledConstraintViolation matches its definition.
#include "srmpc/qp/problem_io.h"

#include <cmath>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "common/test_util.h"
#include "srmpc/common/error.h"

namespace srmpc::qp {
namespace {

const char* kSmall = R"({"name":"T","n":2,"m":2,"index_base":0,
  "P":{"i":[0,0,1],"j":[0,1,1],"x":[2.0,0.5,3.0]},
  "q":[1.0,-1.0],"r":4.5,
  "A":{"i":[0,1,1],"j":[0,0,1],"x":[1.0,2.0,-1.0]},
  "l":[null,0.0],"u":[1.0,null],"reference_objective":7.0})";

std::filesystem::path Write(const test::TempDir& dir, const std::string& name,
                            const std::string& text) {
  const auto path = dir / name;
  std::ofstream(path) << text;
  return path;
}

TEST(QpProblemIo, ReadsTripletsAndInfiniteBounds) {
  test::TempDir dir;
  const Problem p = ReadProblemJson(Write(dir, "small.json", kSmall));
  EXPECT_EQ(p.name, "T");
  ASSERT_EQ(p.P.rows(), 2);
  EXPECT_EQ(p.P(0, 0), 2.0);
  EXPECT_EQ(p.P(0, 1), 0.5);
  EXPECT_EQ(p.P(1, 0), 0.5);
  EXPECT_EQ(p.P(1, 1), 3.0);
  EXPECT_EQ(p.A(0, 0), 1.0);
  EXPECT_EQ(p.A(0, 1), 0.0);
  EXPECT_EQ(p.A(1, 0), 2.0);
  EXPECT_EQ(p.A(1, 1), -1.0);
  EXPECT_TRUE(std::isinf(p.l[0]) && p.l[0] < 0);
  EXPECT_TRUE(std::isinf(p.u[1]) && p.u[1] > 0);
  EXPECT_EQ(p.r, 4.5);
  ASSERT_TRUE(p.reference_objective.has_value());
  EXPECT_EQ(*p.reference_objective, 7.0);
}

TEST(QpProblemIo, ErrorsNameTheFileAndField) {
  test::TempDir dir;
  struct Case {
    std::string from, to, field;
  };
  const std::vector<Case> cases = {
      {R"("n":2,)", "", ": n: "},
      {R"("n":2,)", R"("n":-2,)", ": n: "},
      {R"("n":2,)", R"("n":2.5,)", ": n: "},
      {R"("q":[1.0,-1.0])", R"("q":[1.0])", ": q: "},
      {R"("q":[1.0,-1.0])", R"("q":[1.0,null])", ": q[1]: "},
      {R"("l":[null,0.0])", R"("l":[null,"a"])", ": l[1]: "},
      {R"("i":[0,1,1],"j":[0,0,1])", R"("i":[0,5,1],"j":[0,0,1])", ": A.i[1]: "},
      {R"("i":[0,1,1],"j":[0,0,1])", R"("i":[0,1],"j":[0,0,1])", ": A: "},
      {R"("P":{"i":[0,0,1],"j":[0,1,1])", R"("P":{"i":[0,1,1],"j":[0,0,1])", ": P.i[1]: "},
      {R"("l":[null,0.0])", R"("l":[2.0,0.0])", ": l[0]: "},
      {R"("r":4.5)", R"("r":"4.5")", ": r: "},
  };
  for (const Case& c : cases) {
    std::string text = kSmall;
    const size_t at = text.find(c.from);
    ASSERT_NE(at, std::string::npos) << c.from;
    text.replace(at, c.from.size(), c.to);
    const auto path = Write(dir, "bad.json", text);
    try {
      ReadProblemJson(path);
      ADD_FAILURE() << "no error for " << c.field;
    } catch (const srmpc::Error& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(path.string()), std::string::npos) << msg;
      EXPECT_NE(msg.find(c.field), std::string::npos) << msg;
    }
  }
  EXPECT_THROW(ReadProblemJson(Write(dir, "syntax.json", "{\"n\": 2,")), srmpc::Error);
  EXPECT_THROW(ReadProblemJson(dir / "missing.json"), srmpc::Error);
}

TEST(QpProblemIo, ScaledConstraintViolationFollowsItsDefinition) {
  Eigen::MatrixXd A(2, 2);
  A << 1, 1, 100, 0;
  const Eigen::Vector2d l(0.0, -1.0), u(1.0, 1.0);
  // Row 0: a'x = 3 > 1 -> (3 - 1) / max(1, 1, |1*1| + |1*2|) = 2/3; row 1: 100 > 1 ->
  // 99 / max(1, 1, 100) = 0.99.
  EXPECT_NEAR(ScaledConstraintViolation(A, l, u, Eigen::Vector2d(1.0, 2.0)), 0.99, 1e-15);
  EXPECT_EQ(ScaledConstraintViolation(A, l, u, Eigen::Vector2d(0.005, 0.5)), 0.0);
}

}  // namespace
}  // namespace srmpc::qp
