#include "graspeval/pipeline/sampling.hpp"

#include "util/radix_sort.hpp"
#include "util/usable_point.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace graspeval::pipeline {
namespace {

void Require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("SamplingOptions." + what);
}

}  // namespace

void SamplingOptions::Validate() const {
  Require(num_samples >= 0, "num_samples must be >= 0");
  Require(num_samples <= 100000000, "num_samples must be <= 1e8");
  Require(max_attempts_per_sample >= 1, "max_attempts_per_sample must be >= 1");
  Require(min_width_m >= 0.0, "min_width_m must be >= 0");
  Require(max_width_m > min_width_m && std::isfinite(max_width_m),
          "max_width_m must be finite and > min_width_m");
  Require(friction_coefficient > 0.0 && std::isfinite(friction_coefficient),
          "friction_coefficient must be finite and > 0");
  Require(line_radius_m >= 0.001 && line_radius_m <= 0.1, "line_radius_m must be in [0.001, 0.1]");
  Require(num_approach_angles >= 1 && num_approach_angles <= 360,
          "num_approach_angles must be in [1, 360]");
  Require(approach_spread_rad >= 0.0 && approach_spread_rad <= M_PI,
          "approach_spread_rad must be in [0, pi]");
  Require(viewpoint_B.allFinite(), "viewpoint_B must be finite");
  Require(std::abs(tcp_offset_m) <= 0.1, "tcp_offset_m must be in [-0.1, 0.1]");
  Require(!up_B || (up_B->allFinite() && std::abs(up_B->norm() - 1.0) < 1e-6),
          "up_B must be a unit vector");
  Require(num_threads >= 1 && num_threads <= 256, "num_threads must be in [1, 256]");
  Require(max_approach_up_dot >= -1.0 && max_approach_up_dot <= 1.0,
          "max_approach_up_dot must be in [-1, 1]");
}

std::uint64_t DeriveSeed(std::uint64_t seed, std::uint64_t index) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ull * (index + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

Eigen::Matrix4d GraspPose(const Eigen::Vector3d& center_B, const Eigen::Vector3d& closing_y_B,
                          const Eigen::Vector3d& approach_z_B) {
  if (!center_B.allFinite() || !closing_y_B.allFinite() || !approach_z_B.allFinite())
    throw std::invalid_argument("GraspPose: non-finite input");
  const double ny = closing_y_B.norm();
  if (ny < 1e-12) throw std::invalid_argument("GraspPose: zero closing axis");
  const Eigen::Vector3d y = closing_y_B / ny;
  Eigen::Vector3d z = approach_z_B - approach_z_B.dot(y) * y;
  if (z.norm() < 1e-9)
    throw std::invalid_argument("GraspPose: approach parallel to the closing axis");
  z.normalize();
  Eigen::Matrix4d X = Eigen::Matrix4d::Identity();
  X.block<3, 1>(0, 0) = y.cross(z);
  X.block<3, 1>(0, 1) = y;
  X.block<3, 1>(0, 2) = z;
  X.block<3, 1>(0, 3) = center_B;
  return X;
}

namespace {

// The candidates of one pair (p sampled, q opposite): approach directions
// about the closing axis, as the header describes, minus those the screen
// turns down (counted in *screened).
void AppendApproaches(const Eigen::Vector3d& p, const Eigen::Vector3d& q, int index_p, int index_q,
                      const SamplingOptions& options, std::vector<Candidate>* out, long* screened) {
  const int angles = options.num_approach_angles;
  const Eigen::Vector3d center = 0.5 * (p + q);
  const Eigen::Vector3d y = (p - q).normalized();
  Eigen::Vector3d z0 = center - options.viewpoint_B;
  z0 -= z0.dot(y) * y;
  if (z0.norm() < 1e-9) z0 = y.unitOrthogonal();
  z0.normalize();
  const Eigen::Vector3d w = y.cross(z0);
  for (int j = 0; j < angles; ++j) {
    const double theta = angles == 1 ? 0.0
                                     : -options.approach_spread_rad +
                                           2.0 * options.approach_spread_rad * j / (angles - 1);
    const Eigen::Vector3d z = std::cos(theta) * z0 + std::sin(theta) * w;
    if (options.up_B && z.dot(*options.up_B) > options.max_approach_up_dot) continue;
    Candidate cand;
    cand.X_BG = GraspPose(center + options.tcp_offset_m * z, y, z);
    if (options.approach_screen && !options.approach_screen(cand.X_BG)) {
      ++*screened;
      continue;
    }
    cand.pair_width_m = (p - q).norm();
    cand.point_a = index_p;
    cand.point_b = index_q;
    out->push_back(cand);
  }
}

}  // namespace

struct AntipodalSampler::Index {
  // Index fields (Matches()).
  double line_radius_m = 0.0;
  std::optional<Eigen::Vector3d> up_B;
  double plane_offset_m = 0.0;
  double exclude_below_m = -std::numeric_limits<double>::infinity();
  // Points in cell order: positions, unit normals, original column.
  double inv_cell = 0.0;
  std::vector<Eigen::Vector3d> position;
  std::vector<Eigen::Vector3d> normal;
  std::vector<int> original;
  // Open-addressing hash of occupied cells: key -> [begin, end) into the arrays.
  struct Slot {
    std::uint64_t key = kEmpty;
    int begin = 0, end = 0;
  };
  static constexpr std::uint64_t kEmpty = ~0ull;
  std::vector<Slot> slots;
  std::uint64_t mask = 0;
  // The largest angle between an indexed normal and the direction from its
  // point to `viewpoint_B`, radians (pi when unknown); see FacingBound().
  Eigen::Vector3d viewpoint_B = Eigen::Vector3d::Zero();
  double max_facing_angle_rad = M_PI;
  // Bounds of the occupied cells, per axis (empty index: min > max).
  std::int64_t cell_min[3] = {1, 1, 1}, cell_max[3] = {0, 0, 0};
  // Key strides of x and y, and the key of cell (0, 0, 0) negated (see Key()).
  std::uint64_t stride_x = 1, stride_y = 1, key_offset = 0;
  // With groups: the indexed points of each group that may be drawn as p (the
  // sorted positions), one list a group; empty without groups.
  std::vector<std::vector<int>> group_members;
  std::vector<int> group_labels;  // per group: its label in the caller's `groups`

  // The key of a cell within the bounds: its coordinates counted from
  // cell_min, x slowest and z fastest (so sorting by key sorts by x, y, z; the
  // next z has the next key). Unique while the cells of the bounds number
  // fewer than 2^63 (see the constructor); computed modulo 2^64.
  std::uint64_t Key(std::int64_t x, std::int64_t y, std::int64_t z) const {
    return stride_x * static_cast<std::uint64_t>(x) + stride_y * static_cast<std::uint64_t>(y) +
           static_cast<std::uint64_t>(z) - key_offset;
  }
  std::int64_t CellCoord(double v) const { return static_cast<std::int64_t>(std::floor(v * inv_cell)); }
  static std::uint64_t Hash(std::uint64_t k) {
    k ^= k >> 33;
    k *= 0xff51afd7ed558ccdull;
    k ^= k >> 33;
    return k;
  }
  std::uint64_t CellKey(const Eigen::Vector3d& p) const {
    return Key(CellCoord(p.x()), CellCoord(p.y()), CellCoord(p.z()));
  }
  // Most cells a line search meets are empty; a bit filter answers those
  // without touching the slot table. Dense (bounds of at most kDenseCells
  // cells): one bit per cell of the bounds, by key, exact, and a z scan reads
  // consecutive bits. Otherwise one bit per entry of a table of the occupied
  // cells' hashes, small enough to stay in the first-level cache.
  static constexpr long double kDenseCells = 0x1p26L;  // 8 MB of bits at most
  bool dense = false;
  std::vector<std::uint64_t> filter;
  std::uint64_t filter_mask = 0;
  std::uint64_t FilterBit(std::uint64_t key, std::uint64_t hash) const {
    return dense ? key : (hash >> 20) & filter_mask;
  }
  bool Bit(std::uint64_t bit) const { return (filter[bit >> 6] >> (bit & 63)) & 1u; }
  // The slot of cell `key`, or nullptr. The dense filter is the caller's to
  // read (a z scan skips to the occupied cells with it); the hashed one is
  // tested here.
  const Slot* Find(std::uint64_t key) const {
    const std::uint64_t hash = Hash(key);
    if (!dense && !Bit(FilterBit(key, hash))) return nullptr;
    for (std::uint64_t h = hash & mask;; h = (h + 1) & mask) {
      const Slot& s = slots[h];
      if (s.key == key) return &s;
      if (s.key == kEmpty) return nullptr;
    }
  }
};

namespace {

// floor() for |v| < 2^62 without a library call (std::floor is one without
// SSE4.1); the line search computes six per step.
inline std::int64_t FloorToInt(double v) {
  const std::int64_t i = static_cast<std::int64_t>(v);
  return i - (v < static_cast<double>(i));
}

// The largest angle between a unit normal and the direction from its point to
// the viewpoint, over all indexed points: at most pi/2 when every normal faces
// the sensor (a single view with normals oriented towards it).
double FacingBound(const std::vector<Eigen::Vector3d>& position,
                   const std::vector<Eigen::Vector3d>& normal, const Eigen::Vector3d& viewpoint) {
  double min_cos = 1.0;
  for (size_t k = 0; k < position.size(); ++k) {
    const Eigen::Vector3d s = viewpoint - position[k];
    const double len = s.norm();
    if (!(len > 0.0)) return M_PI;
    min_cos = std::min(min_cos, normal[k].dot(s) / len);
  }
  return std::acos(std::clamp(min_cos, -1.0, 1.0));
}

void RequireIndexFields(const SamplingOptions& o) {
  Require(o.line_radius_m >= 0.001 && o.line_radius_m <= 0.1,
          "line_radius_m must be in [0.001, 0.1]");
  Require(!o.up_B || (o.up_B->allFinite() && std::abs(o.up_B->norm() - 1.0) < 1e-6),
          "up_B must be a unit vector");
}

// Pair searches per group in the first phase of a grouped sampling, at most
// and at least.
constexpr long kPilotSearchesPerGroup = 16;
constexpr long kMinPilotSearchesPerGroup = 4;
// Pair searches per phase after the pilot, at most, in a grouped sampling.
constexpr long kMaxPhaseSearches = 256;

bool Excludes(const SamplingOptions& o) {
  return o.up_B && o.exclude_below_m > -std::numeric_limits<double>::infinity();
}

}  // namespace

AntipodalSampler::AntipodalSampler(PointsView points, NormalsView normals,
                                   const SamplingOptions& index_options,
                                   const std::vector<int>* groups, int min_group_points) {
  RequireIndexFields(index_options);
  if (groups && static_cast<Eigen::Index>(groups->size()) != points.cols())
    throw std::invalid_argument("AntipodalSampler: " + std::to_string(groups->size()) +
                                " group labels for " + std::to_string(points.cols()) + " points");
  Require(min_group_points >= 1, "min_group_points must be >= 1");
  if (points.cols() != normals.cols())
    throw std::invalid_argument("AntipodalSampler: " + std::to_string(points.cols()) +
                                " points but " + std::to_string(normals.cols()) + " normals");
  auto index = std::make_shared<Index>();
  index->line_radius_m = index_options.line_radius_m;
  index->up_B = index_options.up_B;
  index->plane_offset_m = index_options.plane_offset_m;
  index->exclude_below_m = index_options.exclude_below_m;
  Require(index_options.viewpoint_B.allFinite(), "viewpoint_B must be finite");
  index->viewpoint_B = index_options.viewpoint_B;
  index->inv_cell = 1.0 / (2.0 * index_options.line_radius_m);
  const bool exclude = Excludes(index_options);
  std::vector<int> usable;
  usable.reserve(static_cast<size_t>(points.cols()));
  Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();
  for (Eigen::Index i = 0; i < points.cols(); ++i) {
    const Eigen::Vector3d p = points.col(i), n = normals.col(i);
    if (!internal::UsablePoint(p) || !n.allFinite() || n.norm() < 0.5) continue;
    if (exclude &&
        index_options.up_B->dot(p) - index_options.plane_offset_m <= index_options.exclude_below_m)
      continue;
    lo = usable.empty() ? p : lo.cwiseMin(p);
    hi = usable.empty() ? p : hi.cwiseMax(p);
    usable.push_back(static_cast<int>(i));
  }
  std::uint64_t box_cells = 0;  // cells of the bounds
  if (!usable.empty()) {
    // Cells of the line search's box size; larger only where the keys would
    // not be unique (points spread over about 1e9 m on every axis).
    for (;;) {
      long double cells = 1.0L;
      std::uint64_t span[3];
      for (int a = 0; a < 3; ++a) {
        index->cell_min[a] = index->CellCoord(lo[a]);
        index->cell_max[a] = index->CellCoord(hi[a]);
        span[a] = static_cast<std::uint64_t>(index->cell_max[a] - index->cell_min[a]) + 1;
        cells *= static_cast<long double>(span[a]);
      }
      if (cells < 0x1p63L) {
        box_cells = span[0] * span[1] * span[2];
        index->dense = cells <= Index::kDenseCells;
        index->stride_y = span[2];
        index->stride_x = span[1] * span[2];
        index->key_offset = 0;
        index->key_offset = index->Key(index->cell_min[0], index->cell_min[1], index->cell_min[2]);
        break;
      }
      index->inv_cell *= 0.5;
    }
  }
  // Cell order, points of a cell in input order (a stable radix sort of the
  // keys, which lie in [0, box_cells)).
  std::vector<std::uint64_t> keys;
  keys.reserve(usable.size());
  for (const int i : usable) keys.push_back(index->CellKey(points.col(i)));
  internal::RadixSort(&keys, &usable, box_cells);
  const size_t m = keys.size();
  index->position.resize(m);
  index->normal.resize(m);
  index->original.resize(m);
  size_t cells = 0;
  for (size_t k = 0; k < m; ++k) {
    const int i = usable[k];
    index->position[k] = points.col(i);
    index->normal[k] = Eigen::Vector3d(normals.col(i)).normalized();
    index->original[k] = i;
    cells += (k == 0 || keys[k] != keys[k - 1]);
  }
  index->max_facing_angle_rad = FacingBound(index->position, index->normal, index->viewpoint_B);
  if (groups) {
    int num_groups = 0;
    for (const int g : *groups) num_groups = std::max(num_groups, g + 1);
    std::vector<std::vector<int>> members(static_cast<size_t>(num_groups));
    for (size_t k = 0; k < m; ++k) {
      const int g = (*groups)[static_cast<size_t>(index->original[k])];
      if (g >= 0) members[static_cast<size_t>(g)].push_back(static_cast<int>(k));
    }
    for (size_t g = 0; g < members.size(); ++g)
      if (static_cast<int>(members[g].size()) >= min_group_points) {
        index->group_members.push_back(std::move(members[g]));
        index->group_labels.push_back(static_cast<int>(g));
      }
    // One group holding every point shares nothing: draw as without groups.
    // group_labels keeps that group's label: every search is on it.
    if (index->group_members.size() == 1 && index->group_members[0].size() == m)
      index->group_members.clear();
  }
  size_t capacity = 16;
  while (capacity < 2 * cells) capacity *= 2;
  index->slots.assign(capacity, Index::Slot{});
  index->mask = capacity - 1;
  if (index->dense) {
    index->filter.assign(static_cast<size_t>(box_cells / 64 + 1), 0);
  } else {
    size_t filter_bits = 1u << 15;
    while (filter_bits < 16 * cells) filter_bits *= 2;
    index->filter.assign(filter_bits / 64, 0);
    index->filter_mask = filter_bits - 1;
  }
  for (size_t k = 0; k < m;) {
    size_t e = k + 1;
    while (e < m && keys[e] == keys[k]) ++e;
    const std::uint64_t hash = Index::Hash(keys[k]);
    std::uint64_t h = hash & index->mask;
    while (index->slots[h].key != Index::kEmpty) h = (h + 1) & index->mask;
    index->slots[h] = {keys[k], static_cast<int>(k), static_cast<int>(e)};
    const std::uint64_t bit = index->FilterBit(keys[k], hash);
    index->filter[bit >> 6] |= std::uint64_t{1} << (bit & 63);
    k = e;
  }
  index_ = std::move(index);
}

bool AntipodalSampler::Matches(const SamplingOptions& o) const {
  const Index& x = *index_;
  if (o.line_radius_m != x.line_radius_m) return false;
  const bool ex = Excludes(o),
             ex_self = x.up_B && x.exclude_below_m > -std::numeric_limits<double>::infinity();
  if (ex != ex_self) return false;
  if (!ex) return true;
  // Within rounding: a plane passed through another normalisation is the same plane.
  return (*o.up_B - *x.up_B).cwiseAbs().maxCoeff() <= 1e-9 &&
         std::abs(o.plane_offset_m - x.plane_offset_m) <= 1e-9 &&
         std::abs(o.exclude_below_m - x.exclude_below_m) <= 1e-9;
}

int AntipodalSampler::num_indexed() const { return static_cast<int>(index_->position.size()); }

int AntipodalSampler::num_groups() const { return static_cast<int>(index_->group_members.size()); }
const std::vector<int>& AntipodalSampler::group_labels() const { return index_->group_labels; }

std::vector<Candidate> AntipodalSampler::Sample(const SamplingOptions& options, std::uint64_t seed,
                                                SamplingStats* stats) const {
  options.Validate();
  if (!Matches(options))
    throw std::invalid_argument(
        "AntipodalSampler::Sample: the options' index fields (line_radius_m, up_B, "
        "plane_offset_m, exclude_below_m) differ from the sampler's");
  if (stats) *stats = SamplingStats{};
  std::vector<Candidate> out;
  const Index& x = *index_;
  const size_t m = x.position.size();
  if (options.num_samples == 0 || m == 0) return out;

  const double cone_half_angle = std::atan(options.friction_coefficient);
  const double cos_cone = std::cos(cone_half_angle);
  // Hidden-partner bound: an accepted q has its normal within the cone about
  // u = (q - p)/|q - p| and within max_facing of the direction to the
  // viewpoint, so the line direction w makes at most cone + max_facing +
  // atan(r / a) + asin(|q - p| / |v - p|) with the direction from p to the
  // viewpoint (a = q's distance along the line). On a single view (normals
  // facing the sensor, max_facing <= pi/2) lines running away from the sensor
  // can stop after a few steps; the pairs found are the same.
  const double max_facing = x.viewpoint_B == options.viewpoint_B
                                ? x.max_facing_angle_rad
                                : FacingBound(x.position, x.normal, options.viewpoint_B);
  const double facing_budget = cone_half_angle + max_facing;
  const double r = options.line_radius_m, r2 = r * r;
  const int angles = options.num_approach_angles;
  // The bound on pair searches: 4 per pair needed when every approach is
  // emitted, twice that with a screen (on the shared recordings it turns down
  // about half of the approaches).
  const long max_pairs =
      (options.approach_screen ? 8L : 4L) * ((options.num_samples + angles - 1) / angles) + 16;
  out.reserve(static_cast<size_t>(options.num_samples));
  // Sample points along the line, r apart; the cells within 1.12 r of each
  // (cells are 2 r wide) cover every point within r of the line: such a point
  // is within sqrt(r^2 + (r/2)^2) = 1.118 r of the nearest sample.
  const int steps =
      static_cast<int>(std::ceil((options.max_width_m - options.min_width_m) / r)) + 1;

  // Pair k depends only on (seed, k): blocks of pairs are searched in parallel
  // and then used in k order, so the candidates do not depend on num_threads.
  // With groups, pair k first draws its group from `cumulative` (the groups'
  // weights, fixed during a phase), then every attempt draws p within it.
  const auto& groups = x.group_members;
  std::vector<double> cumulative(groups.size(), 0.0);
  // With groups the first phase is a pilot of kPilotSearchesPerGroup searches
  // per group, in turn: a group without pairs (a wall, a box seen face-on)
  // spends every attempt of each search, so its weight has to drop before the
  // bulk of the searches. Later phases are at most kMaxPhaseSearches long, so
  // that the weights follow the yields.
  // With many groups (clutter) the pilot takes fewer searches per group, down
  // to kMinPilotSearchesPerGroup, so that it stays within half the searches
  // allowed; beyond that there is no pilot and the groups are drawn by weight
  // from the start.
  const long num_groups = static_cast<long>(groups.size());
  const long per_group =
      num_groups > 1 ? std::min(kPilotSearchesPerGroup, max_pairs / (2 * num_groups)) : 0;
  const long pilot = per_group >= kMinPilotSearchesPerGroup ? per_group * num_groups : 0;
  // Searches after which a group that found nothing gets no more (never the
  // only group).
  const long give_up_after = num_groups < 2 ? std::numeric_limits<long>::max()
                             : pilot > 0    ? per_group
                                            : kPilotSearchesPerGroup;
  auto find_pair = [&](long k, int* group, int* walks) -> std::pair<int, int> {
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    std::mt19937_64 rng(DeriveSeed(seed, static_cast<std::uint64_t>(k)));
    std::uniform_int_distribution<size_t> pick(0, m - 1);
    const std::vector<int>* members = nullptr;
    if (!groups.empty()) {
      const double u = unit(rng) * cumulative.back();
      // The pilot phase takes the groups in turn.
      const size_t g =
          k < pilot ? static_cast<size_t>(k) % groups.size()
                    : std::min(groups.size() - 1,
                               static_cast<size_t>(std::upper_bound(cumulative.begin(), cumulative.end(), u) -
                                                   cumulative.begin()));
      *group = static_cast<int>(g);
      members = &groups[g];
    }
    for (int attempt = 0; attempt < options.max_attempts_per_sample; ++attempt) {
      ++*walks;
      const size_t ip =
          members
              ? static_cast<size_t>(
                    (*members)[std::uniform_int_distribution<size_t>(0, members->size() - 1)(rng)])
              : pick(rng);
      const Eigen::Vector3d p = x.position[ip];
      const Eigen::Vector3d n_p = x.normal[ip];
      // The line direction: uniform over the friction cone about the inward
      // normal -n_p (Dex-Net), so that chords between visible points of a
      // single view are found, not only exact antipodes through the centre.
      const double alpha = cone_half_angle * std::sqrt(unit(rng));
      const double azimuth = 2.0 * M_PI * unit(rng);
      const Eigen::Vector3d e1 = n_p.unitOrthogonal(), e2 = n_p.cross(e1);
      const Eigen::Vector3d n = (std::cos(alpha) * n_p - std::sin(alpha) * (std::cos(azimuth) * e1 +
                                                                            std::sin(azimuth) * e2))
                                    .normalized();
      // Walk the line from p outwards. The cell boxes of successive samples
      // move monotonically along each axis, so a cell met before lies in the
      // previous box: skipping those scans each cell once without a set. The
      // walk stops once every point nearer than the best found so far has
      // been seen (a point at distance a along the line lies in the box of the
      // sample nearest a), and when the box has left the index's bounds (the
      // line never comes back into a box).
      const double half = 1.12 * r;
      // Angle between w = -n and the direction to the viewpoint, and the
      // part of the bound that does not depend on a.
      const Eigen::Vector3d to_view = options.viewpoint_B - p;
      const double view_dist = to_view.norm();
      const double line_angle =
          view_dist > 0.0 ? std::acos(std::clamp(-n.dot(to_view) / view_dist, -1.0, 1.0)) : 0.0;
      const double spread = options.max_width_m * options.max_width_m + r2;
      const double excess =
          line_angle - facing_budget -
          (view_dist * view_dist > spread ? std::asin(std::sqrt(spread) / view_dist) : M_PI);
      // excess > atan(r / a) <=> a > r / tan(excess) for excess in (0, pi/2).
      const double exit_after = excess <= 0.0          ? std::numeric_limits<double>::infinity()
                                : excess >= 0.5 * M_PI ? 0.0
                                                       : r / std::tan(excess);
      double best_along = std::numeric_limits<double>::infinity();
      size_t best_q = m;
      std::int64_t px0 = 1, px1 = 0, py0 = 1, py1 = 0, pz0 = 1, pz1 = 0;  // previous box (empty)
      for (int step = 0; step < steps; ++step) {
        const double t = std::min(options.min_width_m + r * step, options.max_width_m);
        if (t > best_along + 0.5 * r) break;
        // Every point with a < t - r/2 was in an earlier box; beyond that,
        // atan(r / a) <= atan(r / (t - r/2)).
        if (t - 0.5 * r > exit_after) break;
        const Eigen::Vector3d c = p - t * n;
        const Eigen::Vector3d lo = (c.array() - half) * x.inv_cell,
                              hi = (c.array() + half) * x.inv_cell;
        std::int64_t x0 = FloorToInt(lo.x()), x1 = FloorToInt(hi.x());
        std::int64_t y0 = FloorToInt(lo.y()), y1 = FloorToInt(hi.y());
        std::int64_t z0 = FloorToInt(lo.z()), z1 = FloorToInt(hi.z());
        if (x0 > x.cell_max[0] || x1 < x.cell_min[0] || y0 > x.cell_max[1] || y1 < x.cell_min[1] ||
            z0 > x.cell_max[2] || z1 < x.cell_min[2])
          break;
        // Only cells within the bounds have keys (the others are empty).
        x0 = std::max(x0, x.cell_min[0]), x1 = std::min(x1, x.cell_max[0]);
        y0 = std::max(y0, x.cell_min[1]), y1 = std::min(y1, x.cell_max[1]);
        z0 = std::max(z0, x.cell_min[2]), z1 = std::min(z1, x.cell_max[2]);
        auto scan = [&](std::int64_t cx, std::int64_t cy, std::int64_t cz_begin,
                        std::int64_t cz_end) {
          if (cz_begin > cz_end) return;
          std::uint64_t key = x.Key(cx, cy, cz_begin);
          const std::uint64_t last = key + static_cast<std::uint64_t>(cz_end - cz_begin);
          while (key <= last) {
            if (x.dense) {
              // Straight to the next occupied cell of the run (consecutive keys).
              const std::uint64_t word = x.filter[key >> 6] >> (key & 63);
              if (word == 0) {
                key = (key | 63) + 1;
                continue;
              }
              key += static_cast<std::uint64_t>(__builtin_ctzll(word));
              if (key > last) break;
            }
            const Index::Slot* slot = x.Find(key++);
            if (!slot) continue;
            for (int s = slot->begin; s < slot->end; ++s) {
              const Eigen::Vector3d d = x.position[static_cast<size_t>(s)] - p;
              const double along = -d.dot(n);
              if (along < options.min_width_m || along > options.max_width_m || along > best_along)
                continue;
              if ((d + along * n).squaredNorm() > r2) continue;
              if (along == best_along && x.original[static_cast<size_t>(s)] > x.original[best_q])
                continue;
              const Eigen::Vector3d& nq = x.normal[static_cast<size_t>(s)];
              const Eigen::Vector3d u = d.normalized();  // p -> q
              if (-u.dot(n_p) < cos_cone) continue;      // inside the cone at p (inward -n_p)
              if (u.dot(nq) < cos_cone) continue;  // inside the cone at q (inward -nq, towards p)
              best_along = along;
              best_q = static_cast<size_t>(s);
            }
          }
        };
        for (std::int64_t cx = x0; cx <= x1; ++cx) {
          const bool in_x = cx >= px0 && cx <= px1;
          for (std::int64_t cy = y0; cy <= y1; ++cy) {
            if (in_x && cy >= py0 && cy <= py1) {
              // The z cells outside the previous box's [pz0, pz1].
              scan(cx, cy, z0, std::min(z1, pz0 - 1));
              scan(cx, cy, std::max(z0, pz1 + 1), z1);
            } else {
              scan(cx, cy, z0, z1);
            }
          }
        }
        px0 = x0, px1 = x1, py0 = y0, py1 = y1, pz0 = z0, pz1 = z1;
      }
      if (best_q < m) return {static_cast<int>(ip), static_cast<int>(best_q)};
    }
    return {-1, -1};
  };

  const int threads = std::max(1, options.num_threads);
  std::vector<std::pair<int, int>> pairs;
  std::vector<int> pair_group, pair_walks;
  std::vector<std::vector<Candidate>> pair_candidates;
  std::vector<long> pair_screened;
  // Group weights: the share of a group's pair searches that found a pair,
  // with a prior of one half (Laplace-like), from the phases done so far. Every
  // group starts equal; a group with many antipodal pairs keeps its share. A
  // group whose pilot searches (16, fewer in clutter) all failed (a wall, the
  // floor seen edge-on, a box seen face-on: each search spent all its
  // attempts) gets no more: a group finding a pair in 2 of 10 searches fails
  // 16 in a row with probability 0.8^16 = 3%. When every group is spent so,
  // the sampling stops.
  std::vector<long> tries(groups.size(), 0), found(groups.size(), 0);
  auto reweigh = [&]() {
    double total = 0.0;
    for (size_t g = 0; g < groups.size(); ++g) {
      if (!(found[g] == 0 && tries[g] >= give_up_after))
        total += (static_cast<double>(found[g]) + 0.5) / (static_cast<double>(tries[g]) + 1.0);
      cumulative[g] = total;
    }
    return total > 0.0;
  };
  reweigh();
  // Phases of pairs [k0, k1): the first sized for the pairs needed, the next
  // ones from the yield seen so far (sizes depend on results only, not threads).
  long k0 = 0;
  while (k0 < max_pairs && static_cast<int>(out.size()) < options.num_samples) {
    const long remaining = options.num_samples - static_cast<long>(out.size());
    const double per_pair =
        k0 == 0 || out.empty() ? angles * 0.5 : static_cast<double>(out.size()) / k0;
    long want = static_cast<long>(std::ceil(1.1 * remaining / std::max(per_pair, 0.05))) + 8;
    if (pilot > 0) want = k0 == 0 ? pilot : std::min(want, kMaxPhaseSearches);
    const long k1 = std::min(max_pairs, k0 + std::max(want, 16L));
    pairs.assign(static_cast<size_t>(k1 - k0), {-1, -1});
    pair_group.assign(static_cast<size_t>(k1 - k0), -1);
    pair_walks.assign(static_cast<size_t>(k1 - k0), 0);
    pair_candidates.assign(static_cast<size_t>(k1 - k0), {});
    pair_screened.assign(static_cast<size_t>(k1 - k0), 0);
    auto work = [&](int t) {
      for (long k = k0 + t; k < k1; k += threads) {
        const size_t i = static_cast<size_t>(k - k0);
        pairs[i] = find_pair(k, &pair_group[i], &pair_walks[i]);
        const auto [a, b] = pairs[i];
        if (b < 0) continue;
        // The approaches (and their screen, the costly part) in the searches'
        // threads; they depend on the pair only.
        AppendApproaches(x.position[static_cast<size_t>(a)], x.position[static_cast<size_t>(b)],
                         x.original[static_cast<size_t>(a)], x.original[static_cast<size_t>(b)], options,
                         &pair_candidates[i], &pair_screened[i]);
      }
    };
    // A throw in a worker (a screen's, or GraspPose's on a degenerate pair)
    // is rethrown here, in the caller's thread, after every worker joined.
    std::vector<std::exception_ptr> failed(static_cast<size_t>(threads));
    auto guarded = [&](int t) {
      try {
        work(t);
      } catch (...) {
        failed[static_cast<size_t>(t)] = std::current_exception();
      }
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < threads && t < k1 - k0; ++t) pool.emplace_back(guarded, t);
    guarded(0);
    for (auto& th : pool) th.join();
    for (const std::exception_ptr& e : failed)
      if (e) std::rethrow_exception(e);
    for (long k = k0; k < k1; ++k) {
      const size_t i = static_cast<size_t>(k - k0);
      const bool got = pairs[i].second >= 0;
      if (stats) {
        ++stats->pair_searches;
        stats->line_walks += pair_walks[i];
        stats->pairs_found += got;
      }
      const int g = pair_group[i];
      if (g < 0) continue;
      ++tries[static_cast<size_t>(g)];
      found[static_cast<size_t>(g)] += got;
    }
    const bool any_left = groups.empty() || reweigh();
    for (long k = k0; k < k1 && static_cast<int>(out.size()) < options.num_samples; ++k) {
      const size_t i = static_cast<size_t>(k - k0);
      if (stats) stats->approaches_screened += pair_screened[i];
      for (const Candidate& c : pair_candidates[i]) {
        if (static_cast<int>(out.size()) >= options.num_samples) break;
        out.push_back(c);
      }
    }
    k0 = k1;
    if (!any_left) break;
  }
  if (stats) {
    stats->group_searches = tries;
    stats->group_pairs = found;
  }
  return out;
}

std::vector<Candidate> SampleAntipodalCandidates(PointsView points, NormalsView normals,
                                                 const SamplingOptions& options,
                                                 std::uint64_t seed) {
  options.Validate();
  if (points.cols() != normals.cols())
    throw std::invalid_argument("SampleAntipodalCandidates: " + std::to_string(points.cols()) +
                                " points but " + std::to_string(normals.cols()) + " normals");
  if (options.num_samples == 0) return {};
  return AntipodalSampler(points, normals, options).Sample(options, seed);
}

}  // namespace graspeval::pipeline
