// CBF reader and writer.
#include "graspeval/socp/cbf.hpp"
#include "graspeval/io_error.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <vector>

#include "util/printable.hpp"

namespace graspeval::socp {

namespace {

enum class ConeKind { kFree, kNonneg, kNonpos, kZero, kQuad, kRotated };

struct ConeBlock {
  ConeKind kind;
  long size;
};

struct Line {
  std::string_view text;
  long number;
};

class Reader {
 public:
  Reader(const std::string& text, std::string name) : name_(std::move(name)), bytes_(text.size()) {
    size_t pos = 0;
    long number = 0;
    while (pos < text.size()) {
      size_t end = text.find('\n', pos);
      if (end == std::string::npos) end = text.size();
      ++number;
      std::string_view line(text.data() + pos, end - pos);
      while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '\t'))
        line.remove_suffix(1);
      while (!line.empty() && (line.front() == ' ' || line.front() == '\t')) line.remove_prefix(1);
      if (!line.empty() && line.front() != '#') lines_.push_back({line, number});
      pos = end + 1;
    }
    last_line_ = number;
  }

  [[noreturn]] void Fail(long line, const std::string& what) const {
    throw IoError(name_, line, {}, ::graspeval::internal::Printable(what));
  }

  bool AtEnd() const { return next_ >= lines_.size(); }
  const Line& Next(const char* context) {
    if (AtEnd()) Fail(last_line_, std::string("unexpected end of file in ") + context);
    return lines_[next_++];
  }
  size_t RemainingLines() const { return lines_.size() - next_; }
  size_t bytes() const { return bytes_; }

  // Splits a line into exactly `count` whitespace-separated tokens.
  std::vector<std::string_view> Tokens(const Line& line, size_t count, const char* context) const {
    std::vector<std::string_view> out;
    std::string_view t = line.text;
    while (!t.empty()) {
      size_t i = 0;
      while (i < t.size() && t[i] != ' ' && t[i] != '\t') ++i;
      out.push_back(t.substr(0, i));
      t.remove_prefix(i);
      while (!t.empty() && (t.front() == ' ' || t.front() == '\t')) t.remove_prefix(1);
    }
    if (out.size() != count)
      Fail(line.number, std::string(context) + ": expected " + std::to_string(count) +
                            " fields, got " + std::to_string(out.size()) + " (" +
                            ::graspeval::internal::Quoted(line.text, 80) + ")");
    return out;
  }

  long Integer(std::string_view tok, long line, const char* context, long lo, long hi) const {
    const std::string s(tok);
    char* end = nullptr;
    errno = 0;
    const long long v = std::strtoll(s.c_str(), &end, 10);
    if (s.empty() || *end != '\0' || errno == ERANGE)
      Fail(line,
           std::string(context) + ": " + ::graspeval::internal::Quoted(s) + " is not an integer");
    if (v < lo || v > hi)
      Fail(line, std::string(context) + ": " + ::graspeval::internal::Printable(s, 40) +
                     " is out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return static_cast<long>(v);
  }

  // An entry count: each entry takes one line, so more than the remaining lines
  // means a truncated file (checked before anything is allocated for them).
  long Count(std::string_view tok, long line, const char* context) const {
    const long v = Integer(tok, line, context, 0, std::numeric_limits<long>::max());
    const long left = static_cast<long>(RemainingLines());
    if (v > left)
      Fail(line, std::string(context) + ": declares " + std::to_string(v) + " entries but only " +
                     std::to_string(left) + " lines follow (unexpected end of file)");
    return v;
  }

  double Real(std::string_view tok, long line, const char* context) const {
    const std::string s(tok);
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    if (s.empty() || *end != '\0')
      Fail(line,
           std::string(context) + ": " + ::graspeval::internal::Quoted(s) + " is not a number");
    if (!std::isfinite(v))
      Fail(line, std::string(context) + ": " + ::graspeval::internal::Quoted(s) + " is not finite");
    return v;
  }

 private:
  std::string name_;
  size_t bytes_;
  std::vector<Line> lines_;
  size_t next_ = 0;
  long last_line_ = 0;
};

ConeKind ParseConeKind(const Reader& r, std::string_view tok, long line) {
  if (tok == "F") return ConeKind::kFree;
  if (tok == "L+") return ConeKind::kNonneg;
  if (tok == "L-") return ConeKind::kNonpos;
  if (tok == "L=") return ConeKind::kZero;
  if (tok == "Q") return ConeKind::kQuad;
  if (tok == "QR") return ConeKind::kRotated;
  r.Fail(line, "unsupported cone " + ::graspeval::internal::Quoted(tok) +
                   " (supported: F, L+, L-, L=, Q, QR)");
}

// Reads "count k" then k cone lines; the sizes must add up to count.
// A coordinate section: a count line, then that many entry lines of `arity`
// tokens each; parse(tokens, line number) gives each entry, appended to *out.
template <typename V, typename Parse>
void ReadEntries(Reader& r, const char* keyword, size_t arity, V* out, Parse&& parse) {
  const Line& l = r.Next(keyword);
  const long nnz = r.Count(r.Tokens(l, 1, keyword)[0], l.number, keyword);
  out->reserve(out->size() + size_t(nnz));
  for (long k = 0; k < nnz; ++k) {
    const Line& e = r.Next(keyword);
    out->push_back(parse(r.Tokens(e, arity, keyword), e.number));
  }
}

std::vector<ConeBlock> ReadConeList(Reader& r, const char* keyword, long max_count, long* count) {
  const Line& head = r.Next(keyword);
  auto tok = r.Tokens(head, 2, keyword);
  *count = r.Integer(tok[0], head.number, keyword, 0, max_count);
  const long k = r.Count(tok[1], head.number, keyword);
  std::vector<ConeBlock> cones;
  cones.reserve(k);
  long total = 0;
  for (long i = 0; i < k; ++i) {
    const Line& l = r.Next(keyword);
    auto t = r.Tokens(l, 2, keyword);
    const ConeKind kind = ParseConeKind(r, t[0], l.number);
    const long size = r.Integer(t[1], l.number, keyword, 1, *count);
    if (kind == ConeKind::kRotated && size < 2) r.Fail(l.number, std::string(keyword) + ": QR cone of size < 2");
    total += size;
    if (total > *count)
      r.Fail(l.number, std::string(keyword) + ": cone sizes exceed the declared " + std::to_string(*count));
    cones.push_back({kind, size});
  }
  if (total != *count)
    r.Fail(head.number, std::string(keyword) + ": cone sizes add up to " + std::to_string(total) + ", not " +
                            std::to_string(*count));
  return cones;
}

// A sparse row: (column, value) pairs.
using Row = std::vector<std::pair<int, double>>;

}  // namespace

CbfModel ParseCbf(const std::string& text, const std::string& name) {
  Reader r(text, name);
  // Entry counts are bounded by the lines that follow (Reader::Count); the number
  // of variables and constraints, which need no line each, is capped by the byte
  // count (plus slack) so that a header cannot request absurd memory.
  const long max_dim = std::min<long>(std::numeric_limits<int>::max() / 4, 16 * static_cast<long>(r.bytes()) + 1024);

  bool have_ver = false, have_var = false, have_con = false;
  bool maximize = false;
  long n = 0, mcon = 0;
  std::vector<ConeBlock> var_cones, con_cones;
  std::vector<std::pair<int, double>> obj;
  double obj_const = 0.0;
  std::vector<std::pair<long, std::pair<int, double>>> acoord;  // (row, (col, val))
  std::vector<std::pair<long, double>> bcoord;

  while (!r.AtEnd()) {
    const Line& kw = r.Next("keyword");
    const std::string_view key = kw.text;
    if (!have_ver && key != "VER")
      r.Fail(kw.number,
             "expected VER as the first keyword, got " + ::graspeval::internal::Quoted(key));
    if (key == "VER") {
      const Line& l = r.Next("VER");
      auto t = r.Tokens(l, 1, "VER");
      r.Integer(t[0], l.number, "VER", 1, 3);
      have_ver = true;
    } else if (key == "OBJSENSE") {
      const Line& l = r.Next("OBJSENSE");
      auto t = r.Tokens(l, 1, "OBJSENSE");
      if (t[0] == "MIN") maximize = false;
      else if (t[0] == "MAX") maximize = true;
      else
        r.Fail(l.number,
               "OBJSENSE: expected MIN or MAX, got " + ::graspeval::internal::Quoted(t[0]));
    } else if (key == "VAR") {
      if (have_var) r.Fail(kw.number, "VAR given twice");
      var_cones = ReadConeList(r, "VAR", max_dim, &n);
      have_var = true;
    } else if (key == "CON") {
      if (have_con) r.Fail(kw.number, "CON given twice");
      con_cones = ReadConeList(r, "CON", max_dim, &mcon);
      have_con = true;
    } else if (key == "OBJACOORD") {
      if (!have_var) r.Fail(kw.number, "OBJACOORD before VAR");
      ReadEntries(r, "OBJACOORD", 2, &obj, [&](const auto& t, long line) {
        const int j = static_cast<int>(r.Integer(t[0], line, "OBJACOORD variable index", 0, n - 1));
        return std::make_pair(j, r.Real(t[1], line, "OBJACOORD value"));
      });
    } else if (key == "OBJBCOORD") {
      const Line& l = r.Next("OBJBCOORD");
      obj_const += r.Real(r.Tokens(l, 1, "OBJBCOORD")[0], l.number, "OBJBCOORD value");
    } else if (key == "ACOORD") {
      if (!have_var || !have_con) r.Fail(kw.number, "ACOORD before VAR and CON");
      ReadEntries(r, "ACOORD", 3, &acoord, [&](const auto& t, long line) {
        const long i = r.Integer(t[0], line, "ACOORD constraint index", 0, mcon - 1);
        const int j = static_cast<int>(r.Integer(t[1], line, "ACOORD variable index", 0, n - 1));
        return std::make_pair(i, std::make_pair(j, r.Real(t[2], line, "ACOORD value")));
      });
    } else if (key == "BCOORD") {
      if (!have_con) r.Fail(kw.number, "BCOORD before CON");
      ReadEntries(r, "BCOORD", 2, &bcoord, [&](const auto& t, long line) {
        const long i = r.Integer(t[0], line, "BCOORD constraint index", 0, mcon - 1);
        return std::make_pair(i, r.Real(t[1], line, "BCOORD value"));
      });
    } else if (key == "INT" || key == "PSDVAR" || key == "PSDCON" || key == "OBJFCOORD" || key == "FCOORD" ||
               key == "HCOORD" || key == "DCOORD" || key == "POWCONES" || key == "POW*CONES" ||
               key == "EXP" || key == "POW" || key == "CHANGE") {
      r.Fail(kw.number, "unsupported keyword " + ::graspeval::internal::Quoted(key) +
                            " (integer, semidefinite and "
                            "power/exponential parts are not supported)");
    } else {
      r.Fail(kw.number, "unknown keyword " + ::graspeval::internal::Quoted(key));
    }
  }
  if (!have_ver) r.Fail(1, "empty file (no VER)");
  if (!have_var) r.Fail(1, "no VAR section");

  // Constraint rows as sparse rows.
  std::vector<Row> rows(mcon);
  for (const auto& e : acoord) rows[e.first].push_back(e.second);
  std::vector<double> bvec(mcon, 0.0);
  for (const auto& e : bcoord) bvec[e.first] += e.second;

  // Output rows: each an expression sum_k coef_k * (row_k . x + b_k), or a variable combination.
  // Represent output G/A rows as triplets directly.
  using Triplet = Eigen::Triplet<double, int>;
  std::vector<Triplet> gt, at;
  std::vector<double> h, b;
  std::vector<int> socs;
  int nonneg_rows = 0;
  const double kS = std::sqrt(0.5);

  // An "expression" is either variable j (when is_var) or CBF constraint row i.
  // emit_g(coefs over expressions, sign) writes one row of h - G x = sum coef * expr.
  auto add_expr_g = [&](int out_row, bool is_var, long idx, double coef) {
    if (is_var) {
      gt.emplace_back(out_row, static_cast<int>(idx), -coef);
    } else {
      for (const auto& [j, v] : rows[idx]) gt.emplace_back(out_row, j, -coef * v);
      h[out_row] += coef * bvec[idx];
    }
  };
  // Pass 1: nonneg rows; pass 2: cones; zero rows go to A.
  for (int pass = 0; pass < 2; ++pass) {
    for (int side = 0; side < 2; ++side) {
      const bool is_var = side == 0;
      const auto& list = is_var ? var_cones : con_cones;
      long start = 0;
      for (const ConeBlock& cb : list) {
        if (pass == 0 && (cb.kind == ConeKind::kNonneg || cb.kind == ConeKind::kNonpos)) {
          const double sgn = cb.kind == ConeKind::kNonneg ? 1.0 : -1.0;
          for (long k = 0; k < cb.size; ++k) {
            const int row = static_cast<int>(h.size());
            h.push_back(0.0);
            add_expr_g(row, is_var, start + k, sgn);
            ++nonneg_rows;
          }
        } else if (pass == 0 && cb.kind == ConeKind::kZero) {
          for (long k = 0; k < cb.size; ++k) {
            const int row = static_cast<int>(b.size());
            if (is_var) {
              at.emplace_back(row, static_cast<int>(start + k), 1.0);
              b.push_back(0.0);
            } else {
              for (const auto& [j, v] : rows[start + k]) at.emplace_back(row, j, v);
              b.push_back(-bvec[start + k]);
            }
          }
        } else if (pass == 1 && (cb.kind == ConeKind::kQuad || cb.kind == ConeKind::kRotated)) {
          const int base = static_cast<int>(h.size());
          h.resize(h.size() + cb.size, 0.0);
          if (cb.kind == ConeKind::kQuad) {
            for (long k = 0; k < cb.size; ++k) add_expr_g(base + static_cast<int>(k), is_var, start + k, 1.0);
          } else {
            add_expr_g(base, is_var, start, kS);
            add_expr_g(base, is_var, start + 1, kS);
            add_expr_g(base + 1, is_var, start, kS);
            add_expr_g(base + 1, is_var, start + 1, -kS);
            for (long k = 2; k < cb.size; ++k) add_expr_g(base + static_cast<int>(k), is_var, start + k, 1.0);
          }
          socs.push_back(static_cast<int>(cb.size));
        }
        start += cb.size;
      }
    }
  }

  CbfModel model;
  model.maximize = maximize;
  model.num_variables = static_cast<int>(n);
  model.num_constraints = static_cast<int>(mcon);
  Problem& prob = model.problem;
  prob.c = Eigen::VectorXd::Zero(n);
  for (const auto& [j, v] : obj) prob.c[j] += v;
  prob.objective_constant = obj_const;
  if (maximize) {
    prob.c = -prob.c;
    prob.objective_constant = -prob.objective_constant;
  }
  prob.A.resize(static_cast<int>(b.size()), static_cast<int>(n));
  prob.A.setFromTriplets(at.begin(), at.end());
  prob.A.makeCompressed();
  prob.b = Eigen::Map<const Eigen::VectorXd>(b.data(), static_cast<long>(b.size()));
  prob.G.resize(static_cast<int>(h.size()), static_cast<int>(n));
  prob.G.setFromTriplets(gt.begin(), gt.end());
  prob.G.makeCompressed();
  prob.h = Eigen::Map<const Eigen::VectorXd>(h.data(), static_cast<long>(h.size()));
  prob.cones.nonneg = nonneg_rows;
  prob.cones.soc = socs;
  return model;
}

CbfModel ReadCbfFile(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw IoError(path, "cannot open file");
  std::stringstream ss;
  ss << f.rdbuf();
  if (f.bad()) throw IoError(path, "read error");
  return ParseCbf(ss.str(), path);
}

std::string WriteCbf(const Problem& problem) {
  std::ostringstream o;
  o.precision(17);
  const long n = problem.c.size(), p = problem.b.size(), m = problem.h.size();
  o << "VER\n3\n\nOBJSENSE\nMIN\n\nVAR\n" << n << " " << (n > 0 ? 1 : 0) << "\n";
  if (n > 0) o << "F " << n << "\n";
  const int ncones = (p > 0) + (problem.cones.nonneg > 0) + static_cast<int>(problem.cones.soc.size());
  o << "\nCON\n" << (p + m) << " " << ncones << "\n";
  if (p > 0) o << "L= " << p << "\n";
  if (problem.cones.nonneg > 0) o << "L+ " << problem.cones.nonneg << "\n";
  for (int q : problem.cones.soc) o << "Q " << q << "\n";
  long nnz_c = 0;
  for (long j = 0; j < n; ++j) nnz_c += problem.c[j] != 0.0;
  o << "\nOBJACOORD\n" << nnz_c << "\n";
  for (long j = 0; j < n; ++j)
    if (problem.c[j] != 0.0) o << j << " " << problem.c[j] << "\n";
  if (problem.objective_constant != 0.0) o << "\nOBJBCOORD\n" << problem.objective_constant << "\n";
  // A x - b in L=, then -G x + h in K.
  o << "\nACOORD\n" << (problem.A.nonZeros() + problem.G.nonZeros()) << "\n";
  for (int j = 0; j < problem.A.outerSize(); ++j)
    for (SparseMatrix::InnerIterator e(problem.A, j); e; ++e) o << e.row() << " " << j << " " << e.value() << "\n";
  for (int j = 0; j < problem.G.outerSize(); ++j)
    for (SparseMatrix::InnerIterator e(problem.G, j); e; ++e)
      o << (p + e.row()) << " " << j << " " << -e.value() << "\n";
  long nnz_b = 0;
  for (long i = 0; i < p; ++i) nnz_b += problem.b[i] != 0.0;
  for (long i = 0; i < m; ++i) nnz_b += problem.h[i] != 0.0;
  o << "\nBCOORD\n" << nnz_b << "\n";
  for (long i = 0; i < p; ++i)
    if (problem.b[i] != 0.0) o << i << " " << -problem.b[i] << "\n";
  for (long i = 0; i < m; ++i)
    if (problem.h[i] != 0.0) o << (p + i) << " " << problem.h[i] << "\n";
  return o.str();
}

}  // namespace graspeval::socp
