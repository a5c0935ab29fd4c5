// graspeval._graspeval: the compiled part of the Python package. The public API
// is graspeval/__init__.py; this file maps numpy arrays onto the library's Eigen
// views and releases the GIL around every piece of C++ work.
//
// Arrays: an (N, 3) C-contiguous float64 array is, byte for byte, a
// column-major 3 x N matrix, so it is mapped (Eigen::Map) and never copied on
// the way in; other float layouts are converted once. The library's own
// containers (Cloud, the Evaluator) then keep their copies as in C++.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "batch.hpp"
#include "cli.hpp"
#include "graspeval/graspeval.hpp"
#include "gripper_json.hpp"
#include "json_dump.hpp"
#include "report/result_json.hpp"
#include "score_io.hpp"

namespace py = pybind11;

namespace graspeval::python {
namespace {

using Clock = std::chrono::steady_clock;

// Seconds on the clock of Python's time.monotonic() (both CLOCK_MONOTONIC).
double MonotonicNow() {
  return std::chrono::duration<double>(Clock::now().time_since_epoch()).count();
}

[[noreturn]] void ValueError(const std::string& what) { throw py::value_error(what); }

// Options are keyword arguments with fixed names; a name that is none of them
// is a bad argument like any other: ValueError naming it (pybind11 alone would
// raise TypeError listing every overload).
void RejectUnknownOptions(const char* where, const py::kwargs& extra) {
  if (extra.empty()) return;
  std::string names;
  for (const auto& kv : extra) names += (names.empty() ? "" : ", ") + py::str(kv.first).cast<std::string>();
  ValueError(names + ": not an option of " + where + " (help(graspeval." + where + ") lists them)");
}

std::string ShapeText(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

// os.fspath(obj) as a string; ValueError naming `field` otherwise.
std::string PathArg(const py::handle& obj, const char* field) {
  try {
    py::object p = py::module_::import("os").attr("fspath")(obj);
    if (py::isinstance<py::str>(p)) return p.cast<std::string>();
  } catch (const py::error_already_set&) {
  }
  ValueError(std::string(field) + ": expected a path (str or os.PathLike), got " +
             std::string(py::str(py::type::handle_of(obj).attr("__name__"))));
}

// A float array of the given trailing shape, as float64 C order: the input
// object itself when it already is one (no copy), else one converted copy.
// `rows` >= 0 requires that many rows.
using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;
DoubleArray FloatArray(const py::handle& obj, const char* field, std::vector<py::ssize_t> trailing,
                       py::ssize_t rows = -1) {
  py::array a = py::array::ensure(obj);
  if (!a)
    ValueError(std::string(field) + ": expected a numpy array (or nested sequences) of numbers");
  const char kind = a.dtype().kind();
  if (kind != 'f' && !(kind == 'i' || kind == 'u'))
    ValueError(std::string(field) + ": expected a float array, got dtype " +
               std::string(py::str(a.dtype())));
  const py::ssize_t ndim = static_cast<py::ssize_t>(trailing.size()) + 1;
  bool ok = a.ndim() == ndim;
  for (std::size_t k = 0; ok && k < trailing.size(); ++k)
    ok = a.shape(static_cast<py::ssize_t>(k) + 1) == trailing[k];
  if (ok && rows >= 0) ok = a.shape(0) == rows;
  if (!ok) {
    std::string want = "(" + (rows >= 0 ? std::to_string(rows) : std::string("N"));
    for (py::ssize_t t : trailing) want += ", " + std::to_string(t);
    ValueError(std::string(field) + ": expected shape " + want + "), got " + ShapeText(a));
  }
  return DoubleArray::ensure(a);
}

// (N, 3) float64 C-order array mapped as the 3 x N matrix it is.
Eigen::Map<const Eigen::Matrix3Xd> Map3(const DoubleArray& a) {
  return Eigen::Map<const Eigen::Matrix3Xd>(a.data(), 3, static_cast<Eigen::Index>(a.shape(0)));
}

Eigen::Vector3d Vector3Arg(const py::handle& obj, const char* field) {
  const DoubleArray a = FloatArray(obj, field, {}, 3);
  const Eigen::Vector3d v(a.data()[0], a.data()[1], a.data()[2]);
  if (!v.allFinite()) ValueError(std::string(field) + ": values must be finite");
  return v;
}

// A read-only numpy view of `data` (rows x cols doubles, C order) kept alive by `owner`.
py::array View(const double* data, py::ssize_t rows, py::ssize_t cols, const py::handle& owner) {
  py::array a(
      py::dtype::of<double>(), std::vector<py::ssize_t>{rows, cols},
      std::vector<py::ssize_t>{static_cast<py::ssize_t>(cols * sizeof(double)), sizeof(double)},
      data, owner);
  py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

// The enum value whose library name (ToString) is `name`; ValueError naming
// `field` and the choices otherwise.
template <class E>
E NamedEnum(const std::string& name, const char* field, std::initializer_list<E> values) {
  std::string choices;
  for (E v : values) {
    if (name == ToString(v)) return v;
    choices += (choices.empty() ? "" : ", ") + std::string(ToString(v));
  }
  ValueError(std::string(field) + ": must be one of " + choices + ", not '" + name + "'");
}

// ---------------------------------------------------------------- JSON <-> Python

template <class Json>
py::object ToPython(const Json& j) {
  switch (j.type()) {
    case nlohmann::detail::value_t::null:
      return py::none();
    case nlohmann::detail::value_t::boolean:
      return py::bool_(j.template get<bool>());
    case nlohmann::detail::value_t::number_integer:
      return py::int_(j.template get<long long>());
    case nlohmann::detail::value_t::number_unsigned:
      return py::int_(j.template get<unsigned long long>());
    case nlohmann::detail::value_t::number_float:
      return py::float_(j.template get<double>());
    case nlohmann::detail::value_t::string:
      return py::str(j.template get_ref<const std::string&>());
    case nlohmann::detail::value_t::array: {
      py::list out(j.size());
      std::size_t i = 0;
      for (const auto& v : j) out[i++] = ToPython(v);
      return std::move(out);
    }
    case nlohmann::detail::value_t::object: {
      py::dict out;
      for (auto it = j.begin(); it != j.end(); ++it) out[py::str(it.key())] = ToPython(it.value());
      return std::move(out);
    }
    default:
      return py::none();
  }
}

nlohmann::json FromPython(const py::handle& obj, const std::string& field) {
  if (obj.is_none()) return nullptr;
  if (py::isinstance<py::bool_>(obj)) return obj.cast<bool>();
  if (py::isinstance<py::int_>(obj)) return obj.cast<long long>();
  if (py::isinstance<py::float_>(obj)) return obj.cast<double>();
  if (py::isinstance<py::str>(obj)) return obj.cast<std::string>();
  if (py::isinstance<py::dict>(obj)) {
    nlohmann::json out = nlohmann::json::object();
    for (const auto& item : py::reinterpret_borrow<py::dict>(obj)) {
      if (!py::isinstance<py::str>(item.first))
        ValueError(field + ": dictionary keys must be strings");
      const std::string key = item.first.cast<std::string>();
      out[key] = FromPython(item.second, field.empty() ? key : field + "." + key);
    }
    return out;
  }
  if (py::isinstance<py::list>(obj) || py::isinstance<py::tuple>(obj)) {
    nlohmann::json out = nlohmann::json::array();
    std::size_t i = 0;
    for (const auto& v : obj) out.push_back(FromPython(v, field + "[" + std::to_string(i++) + "]"));
    return out;
  }
  if (py::isinstance<py::array>(obj)) return FromPython(obj.attr("tolist")(), field);
  if (py::hasattr(obj, "item") && py::hasattr(obj, "dtype"))
    return FromPython(obj.attr("item")(), field);  // numpy scalar
  ValueError((field.empty() ? std::string("value") : field) + ": unsupported value of type " +
             std::string(py::str(py::type::handle_of(obj).attr("__name__"))));
}

// ---------------------------------------------------------------- wrapped types

struct PyCloud {
  std::shared_ptr<const Cloud> cloud;
};

struct PyMesh {
  std::shared_ptr<const Mesh> mesh;
};

struct PyGripper {
  cli::GripperModel model;  // a parallel-jaw gripper or a multi-finger hand
  std::string label;        // the preset name or file given

  const collision::ParallelJawGripper* jaw() const {
    return std::get_if<collision::ParallelJawGripper>(&model);
  }
  const collision::MultiFingerHand* hand() const {
    return std::get_if<collision::MultiFingerHand>(&model);
  }
  std::string name() const { return jaw() ? jaw()->name : hand()->name; }
  /// The parallel-jaw gripper, or ValueError naming `what` for a hand.
  const collision::ParallelJawGripper& Jaw(const std::string& what) const {
    if (!jaw())
      ValueError(what + ": needs a parallel-jaw gripper; " + label + " is a multi-finger hand");
    return *jaw();
  }
};

struct PyScene {
  std::shared_ptr<const pipeline::PreparedScene> prepared;
  std::string label;  // the input's file name, or a description
  double read_s = 0.0;
  std::uint64_t seed = 1;     // of the preparation (reported by evaluate, as the CLI does)
  nlohmann::json completion;  // the summary's "completion" object
};

struct PyResult {
  pipeline::RankResult result;
  report::RunInfo info;
  std::shared_ptr<const pipeline::PreparedScene> prepared;
  std::shared_ptr<const pipeline::Evaluator> evaluator;
  PyGripper gripper;
  double begin_s = 0.0, end_s = 0.0;  // the C++ work, time.monotonic() seconds
  py::object grasps, summary;         // built on first access
};

std::shared_ptr<const Cloud> MakeCloud(const py::handle& points, const py::handle& normals,
                                       const py::object& width, const py::object& height,
                                       const py::object& viewpoint) {
  const DoubleArray p = FloatArray(points, "points", {3});
  const py::ssize_t n = p.shape(0);
  auto cloud = std::make_shared<Cloud>();
  if (width.is_none() != height.is_none())
    ValueError("width, height: give both (an organized cloud) or neither");
  if (!width.is_none()) {
    const long w = width.cast<long>(), h = height.cast<long>();
    if (w <= 0 || h <= 0 || w * h != n)
      ValueError("width, height: width * height must equal the number of points (" +
                 std::to_string(w) + " x " + std::to_string(h) + " != " + std::to_string(n) + ")");
    cloud->width = static_cast<int>(w);
    cloud->height = static_cast<int>(h);
  }
  const Eigen::Map<const Eigen::Matrix3Xd> P = Map3(p);
  for (Eigen::Index i = 0; i < P.cols(); ++i) {
    const bool nan = P.col(i).hasNaN();
    if ((nan && width.is_none()) || (!nan && !P.col(i).allFinite()))
      ValueError(
          "points: row " + std::to_string(i) + " is not finite" +
          (nan ? " (NaN rows mean 'no point' only in organized clouds: give width and height)"
               : ""));
  }
  cloud->points = P;
  if (!normals.is_none()) {
    const DoubleArray nrm = FloatArray(normals, "normals", {3}, n);
    const Eigen::Map<const Eigen::Matrix3Xd> N = Map3(nrm);
    for (Eigen::Index i = 0; i < N.cols(); ++i)
      if (!N.col(i).hasNaN() && !N.col(i).allFinite())
        ValueError("normals: row " + std::to_string(i) + " is infinite");
    cloud->normals = N;
  }
  if (!viewpoint.is_none()) cloud->viewpoint = Vector3Arg(viewpoint, "viewpoint");
  return cloud;
}

PyGripper GripperArg(const py::handle& obj) {
  if (py::isinstance<PyGripper>(obj)) return obj.cast<PyGripper>();
  PyGripper g;
  if (py::isinstance<py::dict>(obj)) {
    const nlohmann::json doc = FromPython(obj, "");
    g.model = cli::ParseGripperJson(doc, "gripper");
    g.label = g.name().empty() ? "gripper" : g.name();
    return g;
  }
  g.label = PathArg(obj, "gripper");
  g.model = cli::LoadGripper(g.label);
  return g;
}

// The Evaluator of one scene, gripper and options, built once per thread count
// (num_threads is an Evaluator option in C++; the Python API takes it per call).
class PyEvaluator {
 public:
  PyEvaluator(PyScene scene, PyGripper gripper, pipeline::EvaluatorOptions options)
      : scene_(std::move(scene)), gripper_(std::move(gripper)), options_(std::move(options)) {
    py::gil_scoped_release release;
    Get(1);  // bad options raise here, at construction
  }

  std::shared_ptr<const pipeline::Evaluator> Get(int threads) const {
    if (threads < 1 || threads > 256) throw std::invalid_argument("threads: must be in [1, 256]");
    std::lock_guard<std::mutex> lock(mutex_);
    auto& e = by_threads_[threads];
    if (!e) {
      pipeline::EvaluatorOptions o = options_;
      o.num_threads = threads;
      e = gripper_.jaw() ? std::make_shared<const pipeline::Evaluator>(*scene_.prepared, *gripper_.jaw(), o)
                         : std::make_shared<const pipeline::Evaluator>(*scene_.prepared, *gripper_.hand(), o);
    }
    return e;
  }

  PyResult Finish(pipeline::RankResult result, std::uint64_t seed,
                  std::shared_ptr<const pipeline::Evaluator> ev, double begin_s,
                  double end_s) const {
    PyResult r;
    r.result = std::move(result);
    r.result.summary.normals_s = scene_.prepared->timings.normals_s;
    r.info.input = scene_.label;
    r.info.gripper = gripper_.label;
    r.info.seed = seed;
    r.info.read_s = scene_.read_s;
    r.info.prepare = scene_.prepared->timings;
    r.info.completion = scene_.completion;
    r.prepared = scene_.prepared;
    r.evaluator = std::move(ev);
    r.gripper = gripper_;
    r.begin_s = begin_s;
    r.end_s = end_s;
    return r;
  }

  const PyScene& scene() const { return scene_; }
  const PyGripper& gripper() const { return gripper_; }
  const pipeline::EvaluatorOptions& options() const { return options_; }

 private:
  PyScene scene_;
  PyGripper gripper_;
  pipeline::EvaluatorOptions options_;
  mutable std::mutex mutex_;
  mutable std::map<int, std::shared_ptr<const pipeline::Evaluator>> by_threads_;
};

std::vector<Eigen::Matrix4d> PosesArg(const py::handle& obj) {
  py::array a = py::array::ensure(obj);
  if (a && a.ndim() == 2) a = a.attr("reshape")(1, 4, 4);
  const DoubleArray p = FloatArray(a ? py::handle(a) : obj, "poses", {4, 4});
  std::vector<Eigen::Matrix4d> poses(static_cast<std::size_t>(p.shape(0)));
  for (std::size_t k = 0; k < poses.size(); ++k) {
    poses[k] = Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(p.data() + 16 * k);
    if (!poses[k].allFinite())
      ValueError("poses[" + std::to_string(k) + "]: values must be finite");
  }
  return poses;
}

py::array PosesArray(const std::vector<pipeline::GraspResult>& grasps) {
  py::array_t<double> out(
      {static_cast<py::ssize_t>(grasps.size()), py::ssize_t(4), py::ssize_t(4)});
  double* d = out.mutable_data();
  for (std::size_t k = 0; k < grasps.size(); ++k)
    Eigen::Map<Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(d + 16 * k) = grasps[k].X_BG;
  return std::move(out);
}

template <class F>
py::array PerGrasp(const std::vector<pipeline::GraspResult>& grasps, F f) {
  using T = decltype(f(grasps[0]));
  py::array_t<T> out(static_cast<py::ssize_t>(grasps.size()));
  for (std::size_t k = 0; k < grasps.size(); ++k) out.mutable_data()[k] = f(grasps[k]);
  return std::move(out);
}

// A result property: `member` of every grasp, as an array.
template <typename T>
auto PerGraspField(T pipeline::GraspResult::*member) {
  return [member](const PyResult& r) {
    return PerGrasp(r.result.grasps, [member](const pipeline::GraspResult& g) { return g.*member; });
  };
}

Eigen::SparseMatrix<double, Eigen::ColMajor, int> CscArg(const py::tuple& t, const char* field) {
  if (t.size() != 5)
    ValueError(std::string(field) + ": expected (rows, cols, data, indices, indptr)");
  const long rows = t[0].cast<long>(), cols = t[1].cast<long>();
  const auto data = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(t[2]);
  const auto indices = py::array_t<int, py::array::c_style | py::array::forcecast>::ensure(t[3]);
  const auto indptr = py::array_t<int, py::array::c_style | py::array::forcecast>::ensure(t[4]);
  if (!data || !indices || !indptr || rows < 0 || cols < 0)
    ValueError(std::string(field) + ": not a CSC matrix");
  if (indptr.size() != cols + 1 || indices.size() != data.size())
    ValueError(std::string(field) +
               ": inconsistent CSC arrays (indptr must have cols + 1 entries)");
  const int* p = indptr.data();
  const int* i = indices.data();
  if (p[0] != 0 || p[cols] != data.size())
    ValueError(std::string(field) + ": inconsistent CSC arrays");
  for (long c = 0; c < cols; ++c) {
    if (p[c + 1] < p[c]) ValueError(std::string(field) + ": indptr must be nondecreasing");
    for (int k = p[c]; k < p[c + 1]; ++k)
      if (i[k] < 0 || i[k] >= rows || (k > p[c] && i[k] <= i[k - 1]))
        ValueError(std::string(field) +
                   ": row indices must be in range and increasing within each column");
  }
  return Eigen::Map<const Eigen::SparseMatrix<double, Eigen::ColMajor, int>>(
      rows, cols, static_cast<Eigen::Index>(data.size()), p, i, data.data());
}

Eigen::VectorXd VectorArg(const py::handle& obj, const char* field) {
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(obj);
  if (!a || a.ndim() != 1) ValueError(std::string(field) + ": expected a 1-D float array");
  return Eigen::Map<const Eigen::VectorXd>(a.data(), a.shape(0));
}

socp::Problem ProblemArg(const py::handle& c, const py::tuple& A, const py::handle& b,
                         const py::tuple& G, const py::handle& h, int nonneg,
                         const std::vector<int>& soc, double objective_constant) {
  socp::Problem p;
  p.c = VectorArg(c, "c");
  p.A = CscArg(A, "A");
  p.b = VectorArg(b, "b");
  p.G = CscArg(G, "G");
  p.h = VectorArg(h, "h");
  p.cones.nonneg = nonneg;
  p.cones.soc = soc;
  p.objective_constant = objective_constant;
  return p;
}

py::dict SolveResultDict(const socp::Result& r) {
  py::dict d;
  auto vec = [](const Eigen::VectorXd& v) {
    py::array_t<double> a(v.size());
    std::copy(v.data(), v.data() + v.size(), a.mutable_data());
    return a;
  };
  d["status"] = std::string(socp::ToString(r.status));
  d["x"] = vec(r.x);
  d["y"] = vec(r.y);
  d["z"] = vec(r.z);
  d["s"] = vec(r.s);
  d["primal_objective"] = r.primal_objective;
  d["dual_objective"] = r.dual_objective;
  d["primal_residual"] = r.primal_residual;
  d["dual_residual"] = r.dual_residual;
  d["gap"] = r.gap;
  d["iterations"] = r.iterations;
  d["setup_time_s"] = r.setup_time_s;
  d["solve_time_s"] = r.solve_time_s;
  return d;
}

py::tuple CscTuple(const socp::SparseMatrix& m) {
  socp::SparseMatrix c = m;
  c.makeCompressed();
  py::array_t<double> data(c.nonZeros());
  py::array_t<int> indices(c.nonZeros()), indptr(c.cols() + 1);
  std::copy(c.valuePtr(), c.valuePtr() + c.nonZeros(), data.mutable_data());
  std::copy(c.innerIndexPtr(), c.innerIndexPtr() + c.nonZeros(), indices.mutable_data());
  std::copy(c.outerIndexPtr(), c.outerIndexPtr() + c.cols() + 1, indptr.mutable_data());
  return py::make_tuple(c.rows(), c.cols(), data, indices, indptr);
}

class PySocpSolver {
 public:
  explicit PySocpSolver(const socp::Settings& s) : solver_(s) {}
  void Setup(const socp::Problem& p) {
    py::gil_scoped_release release;
    solver_.Setup(p);
  }
  void Update(const socp::Problem& p) {
    py::gil_scoped_release release;
    solver_.Update(p);
  }
  bool SamePattern(const socp::Problem& p) const { return solver_.SamePattern(p); }
  py::dict Solve() {
    socp::Result r;
    {
      py::gil_scoped_release release;
      r = solver_.Solve();
    }
    return SolveResultDict(r);
  }

 private:
  socp::Solver solver_;
};


// ------------------------------------------------- batches (graspeval.distributed)
//
// The rank flags are parsed by the command-line tool's own registration
// (cli::AddRankFlags) and checked by its own checks (cli::ValidateRankFlags), so
// option names, defaults and validation have one source; a batch item runs
// cli::RunBatchItem and the merge cli::WriteBatchFiles, so a distributed batch
// writes what `graspeval rank --batch` writes.

struct BatchParse {
  cli::RankFlags flags;
  std::vector<std::string> canonical;                      // the given options, registration order
  std::vector<std::pair<std::string, std::string>> values;  // every option: given or default value
};

bool IsBatchPathOption(const CLI::Option* o) {
  return o->get_positional() || o->check_lname("batch") || o->check_lname("output");
}

std::string OptionName(const CLI::Option* o) {
  return o->get_lnames().empty() ? o->get_name() : o->get_lnames().front();
}

// Parses `args` as `graspeval rank` does, plus an optional positional MANIFEST;
// ValueError on a parse error or a bad value (naming the flag).
BatchParse ParseBatchArgs(const std::vector<std::string>& args, bool validate) {
  BatchParse p;
  CLI::App app{"rank options", "graspeval.distributed"};
  app.set_help_flag();  // --help is the Python front end's
  app.option_defaults()->always_capture_default();
  cli::AddRankFlags(&app, &p.flags);
  app.add_option("manifest", p.flags.batch, "Manifest of inputs, one a line");
  try {
    app.parse(std::vector<std::string>(args.rbegin(), args.rend()));
  } catch (const CLI::ParseError& e) {
    ValueError(e.what());
  }
  for (const CLI::Option* o : app.get_options()) {
    const bool flag = o->get_expected_max() == 0;
    std::string value;
    if (flag) {
      value = o->count() > 0 && o->as<bool>() ? "true" : "false";
    } else if (o->count() > 0) {
      for (const std::string& r : o->reduced_results()) value += (value.empty() ? "" : " ") + r;
    } else {
      value = o->get_default_str();
    }
    if (IsBatchPathOption(o)) continue;
    p.values.emplace_back(OptionName(o), value);
    if (o->count() == 0) continue;
    if (flag) {
      if (value == "true") p.canonical.push_back("--" + OptionName(o));
    } else {
      for (const std::string& r : o->reduced_results()) {
        p.canonical.push_back("--" + OptionName(o));
        p.canonical.push_back(r);
      }
    }
  }
  if (validate) {
    if (p.flags.batch.empty()) ValueError("manifest: required (the file listing the inputs, one a line)");
    cli::ValidateRankFlags(p.flags);
  }
  return p;
}

cli::ManifestItem ManifestItemArg(const py::dict& d) {
  cli::ManifestItem item;
  auto str = [&](const char* key) { return d.contains(key) ? d[key].cast<std::string>() : std::string(); };
  item.line = d.contains("line") ? d["line"].cast<int>() : 0;
  item.input.cloud = str("cloud");
  item.input.depth = str("depth");
  item.input.intrinsics = str("intrinsics");
  item.input.mesh = str("mesh");
  item.input.scene_name = str("scene");
  return item;
}

}  // namespace

void Bind(py::module_& m) {
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const cli::InputError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });

  // ------------------------------------------------------------ Cloud, Mesh
  py::class_<PyCloud>(m, "Cloud", R"doc(
A point cloud in the cloud frame {B} (a sensor cloud: the camera's optical frame,
x right, y down, z forward), metres.

Cloud(points, normals=None, width=None, height=None, viewpoint=None)

points:    (N, 3) float array. An (N, 3) C-contiguous float64 array is read in
           place; other float layouts are converted once. Rows must be finite,
           except that an organized cloud (width and height given) marks pixels
           without a reading with NaN rows.
normals:   (N, 3) outward unit normals, or None (prepare_scene estimates them).
           NaN rows mean "no normal".
width, height: image size of an organized cloud (width * height == N, row-major
           pixel order).
viewpoint: sensor position (3,) in {B}; None: the origin (a camera-frame cloud).

The arrays a Cloud returns (points, normals, curvature) are read-only views of
its storage, not copies.)doc")
      .def(py::init([](const py::handle& points, const py::handle& normals, const py::object& width,
                       const py::object& height, const py::object& viewpoint) {
             return PyCloud{MakeCloud(points, normals, width, height, viewpoint)};
           }),
           py::arg("points"), py::arg("normals") = py::none(), py::arg("width") = py::none(),
           py::arg("height") = py::none(), py::arg("viewpoint") = py::none())
      .def_property_readonly(
          "points",
          [](py::object self) {
            const Cloud& c = *self.cast<const PyCloud&>().cloud;
            return View(c.points.data(), c.size(), 3, self);
          },
          "(N, 3) points, metres (read-only view)")
      .def_property_readonly(
          "normals",
          [](py::object self) -> py::object {
            const Cloud& c = *self.cast<const PyCloud&>().cloud;
            if (!c.has_normals()) return py::none();
            return View(c.normals.data(), c.size(), 3, self);
          },
          "(N, 3) outward unit normals (read-only view), or None")
      .def_property_readonly(
          "curvature",
          [](py::object self) -> py::object {
            const Cloud& c = *self.cast<const PyCloud&>().cloud;
            if (c.curvature.size() != c.size() || c.size() == 0) return py::none();
            py::array a = View(c.curvature.data(), c.size(), 1, self);
            return a.attr("reshape")(-1);
          },
          "(N,) surface variation lambda0 / (l0 + l1 + l2), or None")
      .def_property_readonly(
          "width",
          [](const PyCloud& c) -> py::object {
            return c.cloud->organized() ? py::object(py::int_(c.cloud->width)) : py::none();
          },
          "image width of an organized cloud, else None")
      .def_property_readonly(
          "height",
          [](const PyCloud& c) -> py::object {
            return c.cloud->organized() ? py::object(py::int_(c.cloud->height)) : py::none();
          },
          "image height of an organized cloud, else None")
      .def_property_readonly(
          "viewpoint",
          [](const PyCloud& c) -> py::object {
            if (!c.cloud->viewpoint) return py::none();
            return py::cast(std::vector<double>{c.cloud->viewpoint->x(), c.cloud->viewpoint->y(),
                                                c.cloud->viewpoint->z()});
          },
          "sensor position [x, y, z] in {B}, or None")
      .def_property_readonly("organized", [](const PyCloud& c) { return c.cloud->organized(); })
      .def("__len__", [](const PyCloud& c) { return c.cloud->size(); })
      .def("__repr__", [](const PyCloud& c) {
        std::string s = "<graspeval.Cloud " + std::to_string(c.cloud->size()) + " points";
        if (c.cloud->organized())
          s += ", " + std::to_string(c.cloud->width) + " x " + std::to_string(c.cloud->height);
        if (c.cloud->has_normals()) s += ", with normals";
        return s + ">";
      });

  py::class_<PyMesh>(m, "Mesh", R"doc(
A triangle mesh: vertices (V, 3) in metres and triangles (F, 3) vertex indices,
counter-clockwise seen from outside.

Mesh(vertices, triangles))doc")
      .def(py::init([](const py::handle& vertices, const py::handle& triangles) {
             const DoubleArray v = FloatArray(vertices, "vertices", {3});
             auto mesh = std::make_shared<Mesh>();
             mesh->vertices = Map3(v);
             if (!mesh->vertices.allFinite()) ValueError("vertices: values must be finite");
             py::array t = py::array::ensure(triangles);
             if (!t || (t.dtype().kind() != 'i' && t.dtype().kind() != 'u') || t.ndim() != 2 ||
                 t.shape(1) != 3)
               ValueError("triangles: expected an (F, 3) integer array");
             const auto ti =
                 py::array_t<long long, py::array::c_style | py::array::forcecast>::ensure(t);
             mesh->triangles.resize(3, ti.shape(0));
             for (py::ssize_t k = 0; k < ti.size(); ++k) {
               const long long idx = ti.data()[k];
               if (idx < 0 || idx >= mesh->vertices.cols())
                 ValueError("triangles: index " + std::to_string(idx) + " out of range");
               mesh->triangles.data()[k] = static_cast<int>(idx);
             }
             return PyMesh{mesh};
           }),
           py::arg("vertices"), py::arg("triangles"))
      .def_property_readonly(
          "vertices",
          [](py::object self) {
            const Mesh& mm = *self.cast<const PyMesh&>().mesh;
            return View(mm.vertices.data(), mm.num_vertices(), 3, self);
          },
          "(V, 3) vertices, metres (read-only view)")
      .def_property_readonly(
          "triangles",
          [](const PyMesh& pm) {
            py::array_t<int> a(
                {static_cast<py::ssize_t>(pm.mesh->num_triangles()), py::ssize_t(3)});
            std::copy(pm.mesh->triangles.data(),
                      pm.mesh->triangles.data() + pm.mesh->triangles.size(), a.mutable_data());
            return a;
          },
          "(F, 3) vertex indices")
      .def("__repr__", [](const PyMesh& pm) {
        return "<graspeval.Mesh " + std::to_string(pm.mesh->num_vertices()) + " vertices, " +
               std::to_string(pm.mesh->num_triangles()) + " triangles>";
      });

  m.def(
      "read_cloud",
      [](const py::handle& path) {
        const std::string p = PathArg(path, "path");
        py::gil_scoped_release release;
        return PyCloud{std::make_shared<const Cloud>(perception::ReadCloud(p))};
      },
      py::arg("path"), R"doc(
Reads a point cloud by extension: .pcd (ascii, binary, binary_compressed;
organized or not; VIEWPOINT read), .ply, .xyz/.txt/.pts/.csv (x y z [nx ny nz]).
Raises ValueError naming the file (and line or field) when it cannot be read.)doc");

  m.def(
      "read_depth",
      [](const py::handle& png, const py::handle& intrinsics_json) {
        const std::string d = PathArg(png, "png"), i = PathArg(intrinsics_json, "intrinsics_json");
        py::gil_scoped_release release;
        return PyCloud{std::make_shared<const Cloud>(perception::ReadDepthCloud(d, i))};
      },
      py::arg("png"), py::arg("intrinsics_json"), R"doc(
Reads a depth image (16-bit PNG, 0 = no reading, or float TIFF/EXR) and its
intrinsics JSON {width, height, fx, fy, cx, cy, depth_scale_m_per_unit} into an
organized Cloud in the camera's optical frame (NaN rows where there is no reading).)doc");

  m.def(
      "read_mesh",
      [](const py::handle& path) {
        const std::string p = PathArg(path, "path");
        py::gil_scoped_release release;
        return PyMesh{std::make_shared<const Mesh>(perception::ReadMesh(p))};
      },
      py::arg("path"), "Reads a triangle mesh: .ply, .obj, .stl (units as in the file).");

  // ------------------------------------------------------------ Gripper
  py::class_<PyGripper>(m, "Gripper", R"doc(
A gripper: a parallel-jaw gripper (Gripper("franka_panda"), Gripper("robotiq_2f85")), a
multi-finger hand (Gripper("robotiq_3f_wide"), "robotiq_3f_basic", "circular_3finger"),
the path of a gripper JSON file ("type": "parallel_jaw" or "multi_finger"; see
data/grippers/), or a dict with that JSON's keys. Frame {G}: origin at the TCP, z =
approach; a parallel-jaw gripper closes along y. A hand's grasps have one contact per
finger. The pad and opening properties belong to parallel-jaw grippers (ValueError
for a hand); fingertips lists a hand's fingers.)doc")
      .def(py::init([](const py::handle& spec) { return GripperArg(spec); }), py::arg("spec"))
      .def_property_readonly("name", [](const PyGripper& g) { return g.name(); })
      .def_property_readonly("is_multi_finger", [](const PyGripper& g) { return g.hand() != nullptr; })
      .def_property_readonly(
          "num_fingers",
          [](const PyGripper& g) { return g.hand() ? static_cast<int>(g.hand()->fingertips.size()) : 2; })
      .def_property_readonly("max_opening_m",
                             [](const PyGripper& g) { return g.Jaw("max_opening_m").max_opening_m; })
      .def_property_readonly("min_opening_m",
                             [](const PyGripper& g) { return g.Jaw("min_opening_m").min_opening_m; })
      .def_property_readonly("pad_width_m",
                             [](const PyGripper& g) { return g.Jaw("pad_width_m").pad_width_m; })
      .def_property_readonly("pad_height_m",
                             [](const PyGripper& g) { return g.Jaw("pad_height_m").pad_height_m; })
      .def_property_readonly("pad_center_z_m",
                             [](const PyGripper& g) { return g.Jaw("pad_center_z_m").pad_center_z_m; })
      .def_property_readonly(
          "fingertip_depth_m",
          [](const PyGripper& g) { return pipeline::FingertipDepth(g.Jaw("fingertip_depth_m")); },
          "distance from the TCP to the fingertips along the approach (z of {G}), metres")
      .def_property_readonly(
          "fingertips",
          [](const PyGripper& g) {
            py::list out;
            if (!g.hand()) return out;
            for (const collision::Fingertip& f : g.hand()->fingertips) {
              py::dict d;
              d["position_m"] = std::vector<double>(f.position_m.data(), f.position_m.data() + 3);
              d["closing_direction"] =
                  std::vector<double>(f.closing_direction.data(), f.closing_direction.data() + 3);
              d["travel_m"] = f.travel_m;
              d["radius_m"] = f.radius_m;
              d["length_m"] = f.length_m;
              out.append(d);
            }
            return out;
          },
          "A hand's fingertips in {G} at full opening (position_m, closing_direction, travel_m, "
          "radius_m, length_m); empty for a parallel-jaw gripper")
      .def("__repr__", [](const PyGripper& g) { return "<graspeval.Gripper " + g.label + ">"; });
  m.def(
      "gripper_presets",
      []() {
        std::vector<std::string> names = collision::PresetNames();
        for (const std::string& n : collision::HandPresetNames()) names.push_back(n);
        return names;
      },
      "Names of the built-in grippers: the parallel-jaw presets, then the multi-finger hands.");

  // ------------------------------------------------------------ PreparedScene
  py::class_<PyScene>(m, "PreparedScene", R"doc(
A scene ready for the Evaluator (made by prepare_scene): the cloud with outward
normals, the support plane, the collision scene and the viewpoint.)doc")
      .def_property_readonly(
          "cloud",
          [](const PyScene& s) {
            return PyCloud{std::shared_ptr<const Cloud>(s.prepared, &s.prepared->cloud)};
          },
          "the prepared Cloud (points and outward normals in {B})")
      .def_property_readonly(
          "support_plane",
          [](const PyScene& s) -> py::object {
            if (!s.prepared->support_plane) return py::none();
            const auto& p = *s.prepared->support_plane;
            py::dict d;
            d["normal"] = std::vector<double>{p.normal.x(), p.normal.y(), p.normal.z()};
            d["offset_m"] = p.offset_m;
            return std::move(d);
          },
          "{'normal': unit normal towards free space, 'offset_m': d} (n.p = d on the plane), or "
          "None")
      .def_property_readonly("viewpoint",
                             [](const PyScene& s) {
                               const Eigen::Vector3d& v = s.prepared->viewpoint_B;
                               return std::vector<double>{v.x(), v.y(), v.z()};
                             })
      .def_property_readonly("single_view",
                             [](const PyScene& s) { return s.prepared->single_view; })
      .def_property_readonly("from_mesh", [](const PyScene& s) { return s.prepared->from_mesh; })
      .def_property_readonly("fused", [](const PyScene& s) { return s.prepared->fused; },
                             "viewpoint outside the bounds, but the points hide more than "
                             "max_occluded_fraction of themselves from it (a fused or whole-object cloud)")
      .def_property_readonly("viewpoint_inferred",
                             [](const PyScene& s) { return s.prepared->viewpoint_inferred; },
                             "the viewpoint was inferred from the normals of a one-sided scan saved without "
                             "its sensor position (PrepareOptions::infer_viewpoint_min_normal_resultant)")
      .def_property_readonly("occluded_fraction",
                             [](const PyScene& s) { return s.prepared->occluded_fraction; },
                             "share of the points behind others as seen from the viewpoint (NaN: not measured)")
      .def_property_readonly("normals_reoriented",
                             [](const PyScene& s) { return s.prepared->normals_reoriented; },
                             "the input's normals all faced the viewpoint on a fused cloud and were oriented outward")
      .def_property_readonly("normals_estimated",
                             [](const PyScene& s) { return s.prepared->normals_estimated; })
      .def_property_readonly("num_points", [](const PyScene& s) { return s.prepared->num_points; })
      .def_property_readonly("silhouette_corrected",
                             [](const PyScene& s) { return s.prepared->silhouette_corrected; })
      .def_property_readonly("label", [](const PyScene& s) { return s.label; })
      .def_property_readonly(
          "observed",
          [](const PyScene& s) {
            const std::vector<std::uint8_t>& o = s.prepared->observed;
            py::array_t<bool> a(static_cast<py::ssize_t>(o.size()));
            for (std::size_t i = 0; i < o.size(); ++i) a.mutable_data()[i] = o[i] != 0;
            return a;
          },
          "(N,) bool per point of cloud: True seen by the sensor, False added by the shape "
          "completion")
      .def_property_readonly(
          "num_inferred", [](const PyScene& s) { return s.prepared->num_inferred; },
          "points added by the shape completion")
      .def_property_readonly(
          "completion", [](const PyScene& s) { return ToPython(s.completion); },
          "the summary's 'completion' object: method, clusters tried and completed, shapes")
      .def_property_readonly(
          "timings",
          [](const PyScene& s) {
            py::dict d;
            d["read"] = s.read_s;
            d["normals"] = s.prepared->timings.normals_s;
            d["plane"] = s.prepared->timings.plane_s;
            d["completion"] = s.prepared->timings.completion_s;
            d["scene"] = s.prepared->timings.scene_s;
            d["total"] = s.prepared->timings.total_s;
            return d;
          },
          "wall times of the steps, seconds")
      .def("__repr__", [](const PyScene& s) {
        return "<graspeval.PreparedScene " + s.label + ": " +
               std::to_string(s.prepared->num_points) + " points, " +
               (s.prepared->support_plane ? "support plane" : "no support plane") + ">";
      });

  const pipeline::PrepareOptions po;
  m.def(
      "_prepare_scene",
      [](const py::handle& source, const std::string& label, double read_s,
         const py::object& viewpoint, bool detect_plane, double plane_ransac_distance_m,
         double plane_min_inlier_fraction, double plane_min_normal_agreement, double plane_band_m,
         bool correct_silhouettes,
         int mesh_sample_points, std::uint64_t seed, const std::string& completion,
         double cluster_tolerance_m, double max_completed_extent_m, int threads,
         bool snap_normals_to_primitives, double max_occluded_fraction, const py::kwargs& unknown) {
        RejectUnknownOptions("prepare_scene", unknown);
        pipeline::PrepareOptions o;
        o.completion.method = NamedEnum<perception::CompletionMethod>(
            completion, "completion",
            {perception::CompletionMethod::kNone, perception::CompletionMethod::kPrimitive,
             perception::CompletionMethod::kSymmetry, perception::CompletionMethod::kHull,
             perception::CompletionMethod::kAuto});
        o.cluster_tolerance_m = cluster_tolerance_m;
        o.max_completed_extent_m = max_completed_extent_m;
        if (threads < 1 || threads > 256) ValueError("threads: must be in [1, 256]");
        o.num_threads = threads;  // and the normal and silhouette passes, as the CLI's --threads
        o.normals.num_threads = threads;
        o.silhouette.num_threads = threads;
        o.snap_normals_to_primitives = snap_normals_to_primitives;
        o.max_occluded_fraction = max_occluded_fraction;
        if (!viewpoint.is_none()) o.viewpoint_B = Vector3Arg(viewpoint, "viewpoint");
        o.detect_plane = detect_plane;
        o.plane_ransac_distance_m = plane_ransac_distance_m;
        o.plane_min_inlier_fraction = plane_min_inlier_fraction;
        o.plane_min_normal_agreement = plane_min_normal_agreement;
        o.plane_band_m = plane_band_m;
        o.correct_silhouettes = correct_silhouettes;
        o.mesh_sample_points = mesh_sample_points;
        o.seed = seed;
        PyScene s;
        s.label = label;
        s.read_s = read_s;
        s.seed = seed;
        if (py::isinstance<PyMesh>(source)) {
          const std::shared_ptr<const Mesh> mesh = source.cast<const PyMesh&>().mesh;
          py::gil_scoped_release release;
          s.prepared =
              std::make_shared<const pipeline::PreparedScene>(pipeline::PrepareScene(*mesh, o));
        } else {
          const std::shared_ptr<const Cloud> cloud = source.cast<const PyCloud&>().cloud;
          py::gil_scoped_release release;
          s.prepared =
              std::make_shared<const pipeline::PreparedScene>(pipeline::PrepareScene(*cloud, o));
        }
        s.completion = report::CompletionJson(*s.prepared, o);
        return s;
      },
      py::arg("source"), py::arg("label"), py::arg("read_s"), py::kw_only(),
      py::arg("viewpoint") = py::none(), py::arg("detect_plane") = po.detect_plane,
      py::arg("plane_ransac_distance_m") = po.plane_ransac_distance_m,
      py::arg("plane_min_inlier_fraction") = po.plane_min_inlier_fraction,
      py::arg("plane_min_normal_agreement") = po.plane_min_normal_agreement,
      py::arg("plane_band_m") = po.plane_band_m,
      py::arg("correct_silhouettes") = po.correct_silhouettes,
      py::arg("mesh_sample_points") = po.mesh_sample_points, py::arg("seed") = po.seed,
      py::arg("completion") = std::string(perception::ToString(po.completion.method)),
      py::arg("cluster_tolerance_m") = po.cluster_tolerance_m,
      py::arg("max_completed_extent_m") = po.max_completed_extent_m,
      py::arg("threads") = po.num_threads,
      py::arg("snap_normals_to_primitives") = po.snap_normals_to_primitives,
      py::arg("max_occluded_fraction") = po.max_occluded_fraction);

  // ------------------------------------------------------------ Result
  py::class_<PyResult>(m, "Result", R"doc(
The outcome of Evaluator.rank() or .evaluate().

grasps:   list of dicts with the keys of the command line's JSON output (rank,
          score, status, pose, width_m, object, contacts, metrics)
summary:  dict (candidates, collision_free, scored, holding, objects,
          objects_holding, per_object, status_counts, timings_s, input, gripper, seed, threads)
poses:    (K, 4, 4) X_BG;  scores, widths: (K,);  statuses: list of str;
ranks:    (K,) int (0 for rejected);  objects: (K,) int (-1 when none))doc")
      .def_property_readonly("grasps",
                             [](PyResult& r) {
                               if (!r.grasps) {
                                 py::list out(r.result.grasps.size());
                                 for (std::size_t k = 0; k < r.result.grasps.size(); ++k)
                                   out[k] = ToPython(report::GraspJson(r.result.grasps[k]));
                                 r.grasps = out;
                               }
                               return r.grasps;
                             })
      .def_property_readonly("summary",
                             [](PyResult& r) {
                               if (!r.summary)
                                 r.summary =
                                     ToPython(report::SummaryJson(r.result.summary, r.info));
                               return r.summary;
                             })
      .def_property_readonly("poses", [](const PyResult& r) { return PosesArray(r.result.grasps); })
      .def_property_readonly("scores", PerGraspField(&pipeline::GraspResult::score))
      .def_property_readonly("widths", PerGraspField(&pipeline::GraspResult::width_m))
      .def_property_readonly("ranks", PerGraspField(&pipeline::GraspResult::rank))
      .def_property_readonly("objects", PerGraspField(&pipeline::GraspResult::object))
      .def_property_readonly("candidate_indices", PerGraspField(&pipeline::GraspResult::candidate_index))
      .def_property_readonly("statuses",
                             [](const PyResult& r) {
                               std::vector<std::string> s;
                               for (const auto& g : r.result.grasps)
                                 s.emplace_back(pipeline::ToString(g.status));
                               return s;
                             })
      .def_property_readonly("gripper",
                             [](const PyResult& r) {
                               return r.gripper;
                             })
      .def_property_readonly(
          "_cpp_interval", [](const PyResult& r) { return std::make_pair(r.begin_s, r.end_s); },
          "(begin, end) of the C++ work on time.monotonic()'s clock")
      .def(
          "to_json",
          [](const PyResult& r, int indent) {
            return cli::DumpJson(report::ResultJson(r.result, r.info), indent);
          },
          py::arg("indent") = 1, "The JSON document the command line writes for this result.")
      .def(
          "graspnet_array",
          [](const PyResult& r) {
            const perception::NpyMatrix m = pipeline::GraspNetMatrix(r.result.grasps, r.gripper.Jaw("graspnet_array"));
            py::array_t<double> a(
                {static_cast<py::ssize_t>(m.rows()), static_cast<py::ssize_t>(m.cols())});
            std::copy(m.data(), m.data() + m.size(), a.mutable_data());
            return a;
          },
          "The grasps as graspnetAPI rows, (K, 17) (see write_graspnet).")
      .def(
          "gripper_boxes",
          [](const PyResult& r, int max_count) {
            std::vector<pipeline::DrawnGrasp> drawn;
            {
              py::gil_scoped_release release;
              drawn = r.evaluator->DrawGrasps(r.result.grasps, max_count);
            }
            py::list out;
            for (const auto& d : drawn) {
              py::list boxes;
              for (const auto& b : d.boxes) {
                py::array_t<double> R({py::ssize_t(3), py::ssize_t(3)});
                Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(R.mutable_data()) = b.R;
                boxes.append(
                    py::make_tuple(std::vector<double>{b.center.x(), b.center.y(), b.center.z()}, R,
                                   std::vector<double>{b.half_extents.x(), b.half_extents.y(),
                                                       b.half_extents.z()}));
              }
              py::dict g;
              g["rank"] = d.rank;
              g["score"] = d.score;
              g["boxes"] = boxes;
              out.append(g);
            }
            return out;
          },
          py::arg("max_count") = 5, R"doc(
The gripper boxes (palm, fingers) of the best max_count ranked grasps at their
contact width: a list of {'rank', 'score', 'boxes': [(center (3,), R (3, 3),
half_extents (3,)), ...]} in {B}.)doc")
      .def(
          "write_ply",
          [](const PyResult& r, const py::handle& path, int max_count) {
            const std::string p = PathArg(path, "path");
            py::gil_scoped_release release;
            pipeline::WriteGraspsPly(p, r.prepared->cloud.points,
                                     r.evaluator->DrawGrasps(r.result.grasps, max_count),
                                     &r.prepared->observed);
          },
          py::arg("path"), py::arg("max_count") = 5,
          "Writes the cloud with the best grippers as a PLY (as rank --ply).")
      .def(
          "write_png",
          [](const PyResult& r, const py::handle& path, int max_count) {
            const std::string p = PathArg(path, "path");
            py::gil_scoped_release release;
            pipeline::WriteGraspsPng(p, r.prepared->cloud.points,
                                     r.evaluator->DrawGrasps(r.result.grasps, max_count), {},
                                     &r.prepared->observed);
          },
          py::arg("path"), py::arg("max_count") = 5,
          "Renders the cloud with the best grippers to a PNG (as rank --png).")
      .def("__len__", [](const PyResult& r) { return r.result.grasps.size(); })
      .def("__repr__", [](const PyResult& r) {
        const auto& s = r.result.summary;
        return "<graspeval.Result " + std::to_string(r.result.grasps.size()) + " grasps; " +
               std::to_string(s.candidates) + " candidates, " + std::to_string(s.holding) +
               " hold>";
      });

  // ------------------------------------------------------------ Evaluator
  const pipeline::EvaluatorOptions eo;
  py::class_<PyEvaluator, std::shared_ptr<PyEvaluator>>(m, "Evaluator", R"doc(
Evaluator(scene, gripper="franka_panda", *, contact_model="soft_finger",
          friction_coefficient=0.5, torsional_friction_coefficient_m=0.003,
          mass_kg=0.5, gravity_mps2=None, max_grip_force_n=None,
          compute_force_closure=True, cluster_tolerance_m=0.01, force_weight=0.75,
          inferred="penalize", inferred_score_factor=0.7, inferred_friction_factor=0.8)

Grasp evaluation on a PreparedScene with a parallel-jaw gripper (a preset name,
a gripper JSON path or dict, or a Gripper). The defaults are the library's and
the command line's: soft-finger contacts, mu 0.5, gamma 0.003 m, a 0.5 kg
object, gravity -9.81 m/s^2 along the support plane's up normal (else 9.81 along
+y of {B}), the gripper's own largest squeeze force (franka_panda 70 N,
robotiq_2f85 235 N, else 100 N). Grasps with a contact on completed (unseen)
surface: inferred="penalize" makes them hold with the friction coefficients
scaled by inferred_friction_factor and multiplies their score by
inferred_score_factor per such contact, "reject" gives them status
inferred_contact, "ok" ranks them as any other. Bad values raise ValueError naming the field.

The score of a grasp that holds is 0.75 / (1 + f_max / (m g))
+ 0.25 * clamp(1 - max contact angle / atan(mu), 0, 1).
rank() and evaluate() release the GIL: Python threads can run them at once.)doc")
      .def(py::init([](const PyScene& scene, const py::handle& gripper,
                       const std::string& contact_model, double friction_coefficient,
                       double torsional_friction_coefficient_m, double mass_kg,
                       const py::object& gravity_mps2, const py::object& max_grip_force_n,
                       bool compute_force_closure, double cluster_tolerance_m, double force_weight,
                       const std::string& inferred, double inferred_score_factor,
                       double inferred_friction_factor, const py::kwargs& unknown) {
             RejectUnknownOptions("Evaluator", unknown);
             pipeline::EvaluatorOptions o;
             try {
               o.contact_model.type = mechanics::ParseContactModelType(contact_model);
             } catch (const std::invalid_argument& e) {
               ValueError(std::string("contact_model: ") + e.what());
             }
             o.contact_model.friction_coefficient = friction_coefficient;
             o.contact_model.torsional_friction_coefficient_m = torsional_friction_coefficient_m;
             o.mass_kg = mass_kg;
             if (!gravity_mps2.is_none()) o.gravity_mps2 = Vector3Arg(gravity_mps2, "gravity_mps2");
             if (!max_grip_force_n.is_none()) o.max_grip_force_n = max_grip_force_n.cast<double>();
             o.compute_force_closure = compute_force_closure;
             o.cluster_tolerance_m = cluster_tolerance_m;
             o.score.force_weight = force_weight;
             o.inferred = NamedEnum<pipeline::InferredPolicy>(
                 inferred, "inferred",
                 {pipeline::InferredPolicy::kOk, pipeline::InferredPolicy::kPenalize,
                  pipeline::InferredPolicy::kReject});
             o.inferred_score_factor = inferred_score_factor;
             o.inferred_friction_factor = inferred_friction_factor;
             return std::make_shared<PyEvaluator>(scene, GripperArg(gripper), o);
           }),
           py::arg("scene"), py::arg("gripper") = "franka_panda", py::kw_only(),
           py::arg("contact_model") = std::string(mechanics::ToString(eo.contact_model.type)),
           py::arg("friction_coefficient") = eo.contact_model.friction_coefficient,
           py::arg("torsional_friction_coefficient_m") =
               eo.contact_model.torsional_friction_coefficient_m,
           py::arg("mass_kg") = eo.mass_kg, py::arg("gravity_mps2") = py::none(),
           py::arg("max_grip_force_n") = py::none(),
           py::arg("compute_force_closure") = eo.compute_force_closure,
           py::arg("cluster_tolerance_m") = eo.cluster_tolerance_m,
           py::arg("force_weight") = eo.score.force_weight,
           py::arg("inferred") = std::string(pipeline::ToString(eo.inferred)),
           py::arg("inferred_score_factor") = eo.inferred_score_factor,
           py::arg("inferred_friction_factor") = eo.inferred_friction_factor)
      .def(
          "rank",
          [](const PyEvaluator& self, int num_samples, int top_k, std::uint64_t seed, int threads,
             bool keep_rejected, double min_separation_m, double min_separation_rad, bool screen_approaches,
             const py::kwargs& unknown) {
            RejectUnknownOptions("Evaluator.rank", unknown);
            if (num_samples < 0) ValueError("num_samples: must be >= 0");
            if (top_k < 0) ValueError("top_k: must be >= 0 (0 = all)");
            pipeline::RankOptions ro;
            ro.sampling.num_samples = num_samples;
            ro.seed = seed;
            ro.top_k = top_k;
            ro.keep_rejected = keep_rejected;
            ro.min_separation_m = min_separation_m;
            ro.min_separation_rad = min_separation_rad;
            ro.screen_approaches = screen_approaches;
            py::gil_scoped_release release;
            const double begin = MonotonicNow();
            std::shared_ptr<const pipeline::Evaluator> ev = self.Get(threads);
            pipeline::RankResult r = ev->Rank(ro);
            const double end = MonotonicNow();
            return self.Finish(std::move(r), seed, std::move(ev), begin, end);
          },
          py::arg("num_samples") = 500, py::arg("top_k") = 10, py::arg("seed") = 1,
          py::arg("threads") = 1, py::arg("keep_rejected") = false,
          py::arg("min_separation_m") = pipeline::RankOptions{}.min_separation_m,
          py::arg("min_separation_rad") = pipeline::RankOptions{}.min_separation_rad,
          py::arg("screen_approaches") = pipeline::RankOptions{}.screen_approaches, R"doc(
Samples num_samples antipodal candidates (seeded: the same seed gives the same
ranking for any thread count), evaluates them and returns a Result with the
top_k best that hold (0 = all), best first; keep_rejected adds the rejected
candidates with their status. A holding grasp whose tool centre lies within
min_separation_m (metres) of a better listed one, with a rotation within
min_separation_rad, is left out as a near-duplicate (summary['duplicates']
counts them; 0 lists every grasp). With screen_approaches (parallel jaws) the
sampler drops approaches whose palm meets the points or whose open gripper
reaches below the support plane, and tries the pair's other approaches
(summary['sampling']['approaches_screened'] counts them). The same as
`graspeval rank`.)doc")
      .def(
          "evaluate",
          [](const PyEvaluator& self, const py::handle& poses, const py::object& top_k, int threads,
             bool keep_rejected, const py::kwargs& unknown) {
            RejectUnknownOptions("Evaluator.evaluate", unknown);
            const std::vector<Eigen::Matrix4d> X = PosesArg(poses);
            int k = 0;
            if (!top_k.is_none()) {
              k = top_k.cast<int>();
              if (k < 0) ValueError("top_k: must be >= 0 (0 = all that hold)");
            }
            py::gil_scoped_release release;
            const double begin = MonotonicNow();
            std::shared_ptr<const pipeline::Evaluator> ev = self.Get(threads);
            pipeline::RankResult r;
            if (top_k.is_none()) {
              r = ev->Evaluate(X, 0, true);
              pipeline::OrderByCandidate(&r.grasps);
            } else {
              r = ev->Evaluate(X, k, keep_rejected);
            }
            const double end = MonotonicNow();
            return self.Finish(std::move(r), self.scene().seed, std::move(ev), begin, end);
          },
          py::arg("poses"), py::arg("top_k") = py::none(), py::arg("threads") = 1,
          py::arg("keep_rejected") = false,
          R"doc(
Evaluates given poses X_BG ((K, 4, 4) array, or one (4, 4)). With top_k None
(the default) every pose comes back in the given order with its status (and a
rank when it holds); with top_k = K only the K best that hold, best first (and
the rejected ones after them with keep_rejected). The same as `graspeval evaluate`.)doc")
      .def_property_readonly("gravity_mps2",
                             [](const PyEvaluator& e) {
                               const Eigen::Vector3d g = e.Get(1)->gravity_mps2();
                               return std::vector<double>{g.x(), g.y(), g.z()};
                             })
      .def_property_readonly("max_grip_force_n",
                             [](const PyEvaluator& e) { return e.Get(1)->max_grip_force_n(); })
      .def_property_readonly("num_objects",
                             [](const PyEvaluator& e) { return e.Get(1)->num_objects(); })
      .def_property_readonly("gripper", [](const PyEvaluator& e) { return e.gripper(); })
      .def_property_readonly("scene", [](const PyEvaluator& e) { return e.scene(); });

  // ------------------------------------------------------------ score
  m.def(
      "score",
      [](const py::handle& contacts) {
        cli::ScoreInput in;
        if (py::isinstance<py::dict>(contacts)) {
          in = cli::ParseScoreInput(FromPython(contacts, ""), "contacts");
        } else {
          in = cli::ReadScoreInput(PathArg(contacts, "contacts"));
        }
        mechanics::GraspScores scores;
        {
          py::gil_scoped_release release;
          mechanics::MetricsWorkspace workspace;
          scores = mechanics::ScoreGrasp(in.grasp, in.wrenches, in.metrics, &workspace);
        }
        return ToPython(report::ScoresJson(scores));
      },
      py::arg("contacts"), R"doc(
Scores given contacts (no geometry): the input and output of `graspeval score
--json`. contacts is a dict (or the path of such a JSON file):

  {"contact_model": "soft_finger", "friction_coefficient": 0.5,
   "torsional_friction_coefficient": 0.01,
   "contacts": [{"position": [0.03, 0, 0], "inward_normal": [-1, 0, 0]},
                {"position": [-0.03, 0, 0], "inward_normal": [1, 0, 0]}],
   "wrenches": [{"name": "gravity", "force": [0, 0, -4.905]}]}

(optional: ellipse, center, torque_reference_length, friction_cone_edges,
max_normal_force, metrics). Unknown keys raise ValueError naming them. Returns
{"force_closure", "antipodal", "epsilon", "required_force"} as computed.)doc");

  // ------------------------------------------------------------ graspnet, npy
  m.def(
      "read_npy",
      [](const py::handle& path) {
        const std::string p = PathArg(path, "path");
        perception::NpyMatrix mat;
        {
          py::gil_scoped_release release;
          mat = perception::ReadNpy(p);
        }
        py::array_t<double> a(
            {static_cast<py::ssize_t>(mat.rows()), static_cast<py::ssize_t>(mat.cols())});
        std::copy(mat.data(), mat.data() + mat.size(), a.mutable_data());
        return a;
      },
      py::arg("path"),
      "Reads a 2-D float32/float64 .npy file (the reader the command line uses) as float64.");
  m.def(
      "write_npy",
      [](const py::handle& path, const py::handle& matrix) {
        const std::string p = PathArg(path, "path");
        const py::array in = py::array::ensure(matrix);
        if (!in || in.ndim() != 2) ValueError("matrix: expected a 2-D array");
        const DoubleArray a = FloatArray(in, "matrix", {in.shape(1)});
        const perception::NpyMatrix mat = Eigen::Map<const perception::NpyMatrix>(
            a.data(), static_cast<Eigen::Index>(a.shape(0)), static_cast<Eigen::Index>(a.shape(1)));
        py::gil_scoped_release release;
        perception::WriteNpy(p, mat);
      },
      py::arg("path"), py::arg("matrix"),
      "Writes a 2-D array as a float64 .npy file (the writer the command line uses).");
  m.def("_graspnet_to_poses", [](const py::handle& rows, const PyGripper& gripper,
                                 const std::string& label) {
    const DoubleArray a = FloatArray(rows, label.c_str(), {pipeline::kGraspNetRowSize});
    const perception::NpyMatrix mat = Eigen::Map<const perception::NpyMatrix>(
        a.data(), static_cast<Eigen::Index>(a.shape(0)), pipeline::kGraspNetRowSize);
    const collision::ParallelJawGripper& jaw = gripper.Jaw(label);
    const std::vector<pipeline::GraspNetGrasp> grasps = pipeline::GraspNetFromMatrix(mat, label);
    py::array_t<double> out(
        {static_cast<py::ssize_t>(grasps.size()), py::ssize_t(4), py::ssize_t(4)});
    for (std::size_t k = 0; k < grasps.size(); ++k)
      Eigen::Map<Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(out.mutable_data() + 16 * k) =
          pipeline::GraspNetToPose(grasps[k], jaw);
    return out;
  });
  m.def("_poses_to_graspnet",
        [](const py::handle& poses, const py::handle& widths, const py::handle& scores,
           const py::handle& objects, const PyGripper& gripper) {
          const collision::ParallelJawGripper& jaw = gripper.Jaw("graspnet rows");
          const std::vector<Eigen::Matrix4d> X = PosesArg(poses);
          const auto n = static_cast<py::ssize_t>(X.size());
          const DoubleArray w = FloatArray(widths, "widths", {}, n),
                            s = FloatArray(scores, "scores", {}, n),
                            o = FloatArray(objects, "object_ids", {}, n);
          py::array_t<double> out({n, py::ssize_t(pipeline::kGraspNetRowSize)});
          for (py::ssize_t k = 0; k < n; ++k) {
            const auto row =
                pipeline::PoseToGraspNet(X[static_cast<std::size_t>(k)], w.data()[k], s.data()[k],
                                         static_cast<int>(o.data()[k]), jaw)
                    .Row();
            std::copy(row.data(), row.data() + row.size(),
                      out.mutable_data() + k * pipeline::kGraspNetRowSize);
          }
          return out;
        });

  // ------------------------------------------------------------ socp
  const socp::Settings ss;
  py::class_<PySocpSolver>(m, "_SocpSolver")
      .def(
          py::init([](int max_iterations, double max_time_s, double tol_gap_abs, double tol_gap_rel,
                      double tol_feas, double tol_infeas, double tol_almost_factor,
                      bool equilibrate, int equilibration_iterations, double static_regularization,
                      int iterative_refinement_steps, int dense_cone_max_size, bool verbose,
                      const py::kwargs& unknown) {
            RejectUnknownOptions("socp.Solver", unknown);
            socp::Settings s;
            s.max_iterations = max_iterations;
            s.max_time_s = max_time_s;
            s.tol_gap_abs = tol_gap_abs;
            s.tol_gap_rel = tol_gap_rel;
            s.tol_feas = tol_feas;
            s.tol_infeas = tol_infeas;
            s.tol_almost_factor = tol_almost_factor;
            s.equilibrate = equilibrate;
            s.equilibration_iterations = equilibration_iterations;
            s.static_regularization = static_regularization;
            s.iterative_refinement_steps = iterative_refinement_steps;
            s.dense_cone_max_size = dense_cone_max_size;
            s.verbose = verbose;
            s.Validate();
            return std::make_unique<PySocpSolver>(s);
          }),
          py::kw_only(), py::arg("max_iterations") = ss.max_iterations,
          py::arg("max_time_s") = ss.max_time_s, py::arg("tol_gap_abs") = ss.tol_gap_abs,
          py::arg("tol_gap_rel") = ss.tol_gap_rel, py::arg("tol_feas") = ss.tol_feas,
          py::arg("tol_infeas") = ss.tol_infeas,
          py::arg("tol_almost_factor") = ss.tol_almost_factor,
          py::arg("equilibrate") = ss.equilibrate,
          py::arg("equilibration_iterations") = ss.equilibration_iterations,
          py::arg("static_regularization") = ss.static_regularization,
          py::arg("iterative_refinement_steps") = ss.iterative_refinement_steps,
          py::arg("dense_cone_max_size") = ss.dense_cone_max_size, py::arg("verbose") = ss.verbose)
      .def("setup",
           [](PySocpSolver& s, const py::handle& c, const py::tuple& A, const py::handle& b,
              const py::tuple& G, const py::handle& h, int nonneg, const std::vector<int>& soc,
              double k) { s.Setup(ProblemArg(c, A, b, G, h, nonneg, soc, k)); })
      .def("update",
           [](PySocpSolver& s, const py::handle& c, const py::tuple& A, const py::handle& b,
              const py::tuple& G, const py::handle& h, int nonneg, const std::vector<int>& soc,
              double k) { s.Update(ProblemArg(c, A, b, G, h, nonneg, soc, k)); })
      .def("same_pattern",
           [](const PySocpSolver& s, const py::handle& c, const py::tuple& A, const py::handle& b,
              const py::tuple& G, const py::handle& h, int nonneg, const std::vector<int>& soc,
              double k) { return s.SamePattern(ProblemArg(c, A, b, G, h, nonneg, soc, k)); })
      .def("solve", &PySocpSolver::Solve);

  // ------------------------------------------------------------ batches
  m.def(
      "_batch_options",
      []() {
        cli::RankFlags f;
        CLI::App app{"rank options", "graspeval.distributed"};
        app.set_help_flag();
        app.option_defaults()->always_capture_default();
        cli::AddRankFlags(&app, &f);
        py::list out;
        for (const CLI::Option* o : app.get_options()) {
          if (IsBatchPathOption(o)) continue;
          py::dict d;
          d["name"] = OptionName(o);
          d["flag"] = o->get_expected_max() == 0;
          d["default"] = o->get_expected_max() == 0 ? std::string("false") : o->get_default_str();
          d["required"] = o->get_required();
          d["help"] = o->get_description();
          out.append(d);
        }
        return out;
      },
      "The rank options a batch takes: [{name, flag, default, required, help}], command-line names without '--'.");
  m.def(
      "_batch_parse",
      [](const std::vector<std::string>& args) {
        const BatchParse p = ParseBatchArgs(args, true);
        py::dict d;
        d["manifest"] = p.flags.batch;
        d["output"] = p.flags.common.output;
        d["gripper"] = p.flags.common.gripper;
        d["args"] = p.canonical;
        py::dict values;
        for (const auto& [k, v] : p.values) values[py::str(k)] = v;
        d["values"] = values;
        return d;
      },
      py::arg("args"),
      "Parses rank's command-line options (and an optional positional MANIFEST) with the command-line tool's "
      "parser and checks; ValueError naming the flag. Returns {manifest, output, gripper, args (the given "
      "options in a fixed order, without the manifest and -o), values (every option's value)}.");
  m.def(
      "_batch_manifest",
      [](const std::string& manifest) {
        std::vector<std::string> line_errors;
        std::vector<cli::ManifestItem> items;
        {
          py::gil_scoped_release release;
          items = cli::ReadManifest(manifest, &line_errors);
        }
        py::list out;
        for (std::size_t i = 0; i < items.size(); ++i) {
          py::dict d;
          const cli::SceneInput& in = items[i].input;
          d["line"] = items[i].line;
          d["cloud"] = in.cloud;
          d["depth"] = in.depth;
          d["intrinsics"] = in.intrinsics;
          d["mesh"] = in.mesh;
          d["scene"] = in.scene_name;
          d["error"] = line_errors[i];
          d["label"] = in.Label();
          d["stem"] = cli::BatchStem(i, in.Label());
          out.append(d);
        }
        return out;
      },
      py::arg("manifest"),
      "Reads a batch manifest as `graspeval rank --batch` does: one dict per item (line, cloud, depth, "
      "intrinsics, mesh, scene, error (the line's problem, or ''), label, stem). ValueError on an unreadable "
      "or empty manifest.");
  m.def(
      "_batch_prepare_folder",
      [](const std::string& dir) {
        py::gil_scoped_release release;
        cli::PrepareBatchFolder(dir);
      },
      py::arg("dir"), "Creates the batch's output folder; ValueError when it cannot or names a file.");
  m.def(
      "_batch_item",
      [](const std::vector<std::string>& args, std::size_t index, const py::dict& item) {
        const BatchParse p = ParseBatchArgs(args, true);
        const cli::ManifestItem mi = ManifestItemArg(item);
        const std::string line_error = item.contains("error") ? item["error"].cast<std::string>() : std::string();
        cli::BatchRow row;
        {
          py::gil_scoped_release release;
          row = cli::RunBatchItem(p.flags, mi, line_error, index);
        }
        return ToPython(cli::BatchRowToJson(row));
      },
      py::arg("args"), py::arg("index"), py::arg("item"),
      "Runs item `index` (0-based) of a batch with the GIL released: writes its JSON and thumbnail into the "
      "output folder and returns its row (a dict of plain values). `args` as for _batch_parse, with "
      "--batch MANIFEST and -o DIR; `item` one dict of _batch_manifest.");
  m.def(
      "_batch_merge",
      [](const std::vector<std::string>& args, const py::list& rows) {
        const BatchParse p = ParseBatchArgs(args, true);
        std::vector<cli::BatchRow> parsed;
        for (std::size_t i = 0; i < rows.size(); ++i)
          parsed.push_back(cli::BatchRowFromJson(FromPython(rows[i], "rows[" + std::to_string(i) + "]")));
        {
          py::gil_scoped_release release;
          cli::WriteBatchFiles(p.flags, parsed);
        }
        return cli::BatchTable(parsed) + cli::BatchFooter(p.flags, parsed);
      },
      py::arg("args"), py::arg("rows"),
      "Writes summary.json and index.html of the rows (item order) and returns the table and last line that "
      "`graspeval rank --batch` prints.");
  m.def("_read_cbf", [](const py::handle& path) {
    const std::string p = PathArg(path, "path");
    socp::CbfModel model;
    {
      py::gil_scoped_release release;
      model = socp::ReadCbfFile(p);
    }
    py::dict d;
    auto vec = [](const Eigen::VectorXd& v) {
      py::array_t<double> a(v.size());
      std::copy(v.data(), v.data() + v.size(), a.mutable_data());
      return a;
    };
    d["c"] = vec(model.problem.c);
    d["A"] = CscTuple(model.problem.A);
    d["b"] = vec(model.problem.b);
    d["G"] = CscTuple(model.problem.G);
    d["h"] = vec(model.problem.h);
    d["nonneg"] = model.problem.cones.nonneg;
    d["soc"] = model.problem.cones.soc;
    d["objective_constant"] = model.problem.objective_constant;
    d["maximize"] = model.maximize;
    return d;
  });
}

}  // namespace graspeval::python

PYBIND11_MODULE(_graspeval, m) {
  m.doc() = "graspeval's compiled core; use the graspeval package.";
  m.attr("__version__") = graspeval::Version();
  graspeval::python::Bind(m);
}
