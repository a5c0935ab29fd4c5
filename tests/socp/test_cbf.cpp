// CBF reader: known answers through every supported cone, round trips, and
// rejection of malformed or unsupported input with the line named.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "graspeval/socp/cbf.hpp"
#include "graspeval/socp/solver.hpp"
#include "socp/socp_test_util.hpp"
#include "util/printable.hpp"

namespace graspeval::socp {
namespace {

// max -x0 - x1 + x3 + 5 s.t. (x0, x1, x2) in QR (2 x0 x1 >= x2^2), x3 in L-,
// x2 - 2 = 0, x3 + 1 >= 0, (5, x0 - x1) in Q: optimum 5 - 2 sqrt(2) at x0 = x1 = sqrt(2).
constexpr const char* kAllCones = R"(# every supported cone
VER
3

OBJSENSE
MAX

VAR
5 3
QR 3
L- 1
F 1

CON
4 3
L= 1
L+ 1
Q 2

OBJACOORD
3
0 -1
1 -1
3 1

OBJBCOORD
5

ACOORD
4
0 2 1
1 3 1
3 0 1
3 1 -1

BCOORD
3
0 -2
1 1
2 5
)";

std::string ErrorOf(const std::string& text) {
  try {
    ParseCbf(text, "in.cbf");
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(Cbf, AllConesKnownAnswer) {
  const CbfModel model = ParseCbf(kAllCones, "all.cbf");
  EXPECT_TRUE(model.maximize);
  EXPECT_EQ(model.num_variables, 5);
  EXPECT_EQ(model.problem.b.size(), 1);
  EXPECT_EQ(model.problem.cones.nonneg, 2);  // L- variable and L+ row
  EXPECT_EQ(model.problem.cones.soc, (std::vector<int>{3, 2}));
  // The free variable x4 has no cost: the problem is bounded.
  const Result r = Solve(model.problem);
  ASSERT_EQ(r.status, Status::kSolved);
  EXPECT_NEAR(model.FileObjective(r.primal_objective), 5.0 - 2.0 * std::sqrt(2.0), 1e-7);
  EXPECT_NEAR(r.x[0], std::sqrt(2.0), 1e-4);
  EXPECT_NEAR(r.x[1], std::sqrt(2.0), 1e-4);
  EXPECT_NEAR(r.x[2], 2.0, 1e-7);
  EXPECT_LE(r.primal_residual, 1e-8);
  EXPECT_LE(r.dual_residual, 1e-8);
}

TEST(Cbf, WriteThenReadSolvesTheSameProblem) {
  auto k = test::MakeKnownProblem(12, 3, Cones{4, {3, 5}}, 77);
  k.problem.objective_constant = 1.25;
  const std::string text = WriteCbf(k.problem);
  const CbfModel back = ParseCbf(text, "round.cbf");
  const Result a = Solve(k.problem), b = Solve(back.problem);
  ASSERT_EQ(a.status, Status::kSolved);
  ASSERT_EQ(b.status, Status::kSolved);
  EXPECT_NEAR(a.primal_objective, k.optimum + 1.25, 1e-6 * (1 + std::abs(k.optimum)));
  EXPECT_NEAR(b.primal_objective, a.primal_objective, 1e-7 * (1 + std::abs(k.optimum)));
}

TEST(Cbf, RejectsUnsupportedKeywordsWithLine) {
  const std::string head = "VER\n3\nVAR\n2 1\nF 2\n";
  for (const std::string kw : {"INT", "PSDVAR", "PSDCON", "HCOORD", "DCOORD", "FOO"}) {
    const std::string err = ErrorOf(head + kw + "\n1\n0\n");
    EXPECT_NE(err.find("in.cbf:6:"), std::string::npos) << err;
    EXPECT_NE(err.find(kw), std::string::npos) << err;
  }
  const std::string cone = ErrorOf("VER\n3\nVAR\n3 1\nEXP 3\n");
  EXPECT_NE(cone.find("in.cbf:5:"), std::string::npos) << cone;
  EXPECT_NE(cone.find("EXP"), std::string::npos) << cone;
}

TEST(Cbf, RejectsMalformedInput) {
  // Truncated coordinate list.
  const std::string full = kAllCones;
  const std::string truncated = full.substr(0, full.find("3 1 -1"));
  const std::string e1 = ErrorOf(truncated);
  EXPECT_NE(e1.find("end of file"), std::string::npos) << e1;
  EXPECT_NE(e1.find("in.cbf:"), std::string::npos) << e1;
  // Index out of range, bad number, cone sizes that do not add up.
  EXPECT_NE(ErrorOf("VER\n3\nVAR\n2 1\nF 2\nOBJACOORD\n1\n5 1.0\n").find("in.cbf:8:"), std::string::npos);
  EXPECT_NE(ErrorOf("VER\n3\nVAR\n2 1\nF 2\nOBJACOORD\n1\n0 abc\n").find("not a number"), std::string::npos);
  EXPECT_NE(ErrorOf("VER\n3\nVAR\n3 1\nF 2\n").find("add up"), std::string::npos);
  EXPECT_NE(ErrorOf("VER\n3\nVAR\n2 1\nF 2\nOBJACOORD\n1\n0 nan\n").find("not finite"), std::string::npos);
  EXPECT_NE(ErrorOf("OBJSENSE\nMIN\n").find("VER"), std::string::npos);
  EXPECT_NE(ErrorOf("").find("VER"), std::string::npos);
  // Absurd sizes are refused before anything is allocated for them.
  EXPECT_NE(ErrorOf("VER\n3\nVAR\n1000000000000 1\nF 1000000000000\n").find("out of range"), std::string::npos);
  EXPECT_NE(ErrorOf("VER\n3\nVAR\n2 1\nF 2\nOBJACOORD\n999999999\n0 1\n").find("end of file"), std::string::npos);
}

// A binary file given as CBF: the message quotes a printable, bounded excerpt.
TEST(Cbf, MessagesQuotingBinaryDataStayPrintable) {
  std::string binary(50000, 'x');
  for (size_t i = 0; i < binary.size(); ++i) binary[i] = char(0x80 + (i * 37) % 128);
  for (const std::string& text :
       {binary + "\n", "VER\n3\n" + binary + "\n", "VER\n3\nVAR\n2 " + binary + "\n"}) {
    const std::string e = ErrorOf(text);
    EXPECT_NE(e.find("in.cbf:"), std::string::npos) << e;
    EXPECT_EQ(graspeval::internal::Printable(e, e.size() + 1), e) << "not printable: " << e;
    EXPECT_LT(e.size(), 200u) << e;
  }
  // Valid UTF-8 is quoted as it is.
  EXPECT_NE(ErrorOf("VER\n3\nOBJSENSE\nMAXIM\xc3\x89\n").find("'MAXIM\xc3\x89'"),
            std::string::npos);
}

TEST(Cbf, ReadsDimacsHeader) {
  const CbfModel model = ParseCbf(
      "VER\n1\nOBJSENSE\nMIN\nVAR\n3 1\nL+ 3\nCON\n1 1\nL= 1\nOBJACOORD\n1\n0 1\nACOORD\n3\n0 0 1\n0 1 1\n0 2 1\n"
      "BCOORD\n1\n0 -1\n",
      "lp.cbf");
  // min x0 s.t. x0 + x1 + x2 = 1, x >= 0: optimum 0.
  const Result r = Solve(model.problem);
  ASSERT_EQ(r.status, Status::kSolved);
  EXPECT_NEAR(r.primal_objective, 0.0, 1e-8);
  EXPECT_NEAR(r.x.sum(), 1.0, 1e-8);
}

}  // namespace
}  // namespace graspeval::socp
