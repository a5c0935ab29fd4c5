// graspeval::pipeline interactive page: the cloud and the grippers of a
// ranking as one self-contained HTML file (three.js and its OrbitControls,
// the data and the script inside it), which any browser opens offline.
//
// The page draws the cloud in its recorded colours (Cloud::colors), else grey
// shaded by how squarely each normal faces the sensor; completed (inferred)
// points can be toggled; grippers are solid boxes coloured by score (the
// colours of ScoreColor, relative to the listed grasps, with a colour bar);
// rejected candidates, when given, are drawn per status behind toggles. A list
// of the grasps selects one and shows its metrics: contacts with their forces,
// the required force, the force closure margin, the status and which contacts
// lie on observed or inferred surface. The view orbits (left drag), zooms
// (wheel) and pans (right drag); it starts at the sensor's view.
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "graspeval/cloud.hpp"
#include "graspeval/io_error.hpp"
#include "graspeval/collision/gripper.hpp"
#include "graspeval/pipeline/results.hpp"

namespace graspeval::pipeline {

/// Settings of WriteGraspsHtml().
struct HtmlOptions {
  /// Cloud points written to the page, [1000, 5e6]. A cloud with more finite
  /// points is decimated by an even stride (every k-th finite point, observed
  /// and inferred alike) to at most this many, which keeps the page near 2 MB
  /// for the default (positions as 16-bit integers in the cloud's bounding
  /// box, colours as bytes, base64-encoded).
  long max_points = 200000;
  std::string title = "graspeval";  ///< the page's title (escaped)
  /// Sensor position in {B}: the initial camera sits here, looking along +z of
  /// {B} (the optical frame) at the best grasp. Default: the cloud's viewpoint,
  /// else a camera on -z of the cloud's bounding box.
  std::optional<Eigen::Vector3d> viewpoint_B;
  void Validate() const;  ///< throws std::invalid_argument naming the field
};

/// What WriteGraspsHtml() wrote.
struct HtmlReport {
  std::size_t bytes = 0;    ///< size of the page
  long points = 0;          ///< finite points of the cloud
  long points_written = 0;  ///< points on the page (after decimation)
  int grasps = 0;           ///< grasps listed
};

/// Writes the page to `path` through a temporary file and a rename (no partial
/// file is left). `grasps` best first (RankResult::grasps); `boxes[i]` are the
/// gripper boxes of grasps[i] in {B} (collision::GripperBoxes at its pose and
/// width; empty: listed but not drawn). `observed`: per cloud point, 0 for
/// completed points (PreparedScene::observed), or null. `summary_json`: a JSON
/// object shown on the page (the result's summary), or empty.
/// Throws std::invalid_argument on mismatched sizes, malformed summary JSON or
/// bad options, IoError when the file cannot be written, std::runtime_error
/// when the library was built without three.js (GRASPEVAL_THREE_JS_DIR).
HtmlReport WriteGraspsHtml(const std::string& path, const Cloud& cloud,
                           const std::vector<std::uint8_t>* observed,
                           const std::vector<GraspResult>& grasps,
                           const std::vector<std::vector<collision::OrientedBox>>& boxes,
                           const std::string& summary_json, const HtmlOptions& options = {});

/// `text` with & < > " replaced by their character references, for HTML text and attributes.
std::string HtmlEscape(const std::string& text);

/// True when the library embeds three.js, so WriteGraspsHtml() can write pages.
bool HtmlAvailable();

}  // namespace graspeval::pipeline
