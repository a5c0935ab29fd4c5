// graspeval::pipeline pictures: the cloud with the best grippers drawn in, as a
// PLY to open in a viewer and as a PNG rendered by a small software rasteriser.
// Grippers are drawn as oriented boxes, coloured by score from red (0) to green (1).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "graspeval/cloud.hpp"
#include "graspeval/io_error.hpp"
#include "graspeval/collision/gripper.hpp"

namespace graspeval::pipeline {

/// A gripper to draw: its boxes (palm, fingers) at the grasp pose, its score in
/// [0, 1] (the colour) and its rank (1 = best; 0 = no label).
struct DrawnGrasp {
  std::vector<collision::OrientedBox> boxes;   ///< in {B} (collision::GripperBoxes at the grasp pose)
  double score = 0.0;
  int rank = 0;
  int object = -1;  ///< the object cluster it grasps (GraspResult::object), -1 when none
};

/// sRGB colour of a score: red (0) through yellow to green (1); clamped.
Eigen::Vector3i ScoreColor(double score);

/// Writes a binary little-endian PLY: the finite cloud points (grey, shaded by
/// depth along +z; points whose `observed` flag is 0, the completed unseen
/// surface, in blue) and every box as 12 triangles in its score colour. Writes
/// to a temporary name beside `path` and renames it, so no partial file is
/// left. Throws IoError when the file cannot be written, and
/// std::invalid_argument when `observed` is given with another size than points.
void WriteGraspsPly(const std::string& path, PointsView points, const std::vector<DrawnGrasp>& grasps,
                    const std::vector<std::uint8_t>* observed = nullptr);

/// Settings of the PNG render.
struct RenderOptions {
  int width_px = 640;    ///< [16, 4096]
  int height_px = 480;   ///< [16, 4096]
  /// Camera pose in {B} (optical frame: x right, y down, z forward). Default: the
  /// cloud's viewpoint (else the origin of {B}) with the axes of {B} when every
  /// point lies in front of it (a sensor cloud), else a camera looking along +z
  /// of {B} at the cloud from 2.5 bounding radii away.
  std::optional<Eigen::Isometry3d> X_BCamera;
  int point_size_px = 0;     ///< splat size, [0, 8]; 0 = about the projected point spacing
  int line_width_px = 1;     ///< gripper outline width, [1, 8] (rank 1 is drawn one pixel wider)
  /// Colour by score relative to the drawn grippers (lowest red, highest green;
  /// the legend gives both values) instead of the absolute 0..1 scale.
  bool normalize_colors = true;
  bool label_ranks = true;   ///< print each drawn grasp's rank beside it
  void Validate() const;     ///< throws std::invalid_argument naming the field
};

/// Renders the cloud and the grippers through a pinhole camera and writes a PNG
/// (via a temporary name and rename). The cloud: z-buffered splats in its
/// recorded colours (Cloud::colors), else grey shaded by how squarely each
/// normal faces the camera, else by distance; completed points (`observed` 0)
/// without recorded colours in blue. The grippers: filled boxes in their score
/// colour, flat shaded, z-tested against the cloud (hidden parts faint),
/// outlined (the best rank in white, drawn on top). The camera, unless given:
/// the sensor's view (the cloud's viewpoint, axes of {B}) when every point lies
/// in front of it, else a camera on -z of the scene; framed on the best grasp's
/// object (the drawn grippers on the object of the best-ranked one and the
/// points within 15 cm of them; the whole cloud when none is drawn). A legend
/// band at the bottom holds the colour bar with its score range and notes.
/// Throws IoError when the file cannot be written,
/// std::invalid_argument on bad options or `observed` of another size.
void WriteGraspsPng(const std::string& path, const Cloud& cloud,
                    const std::vector<DrawnGrasp>& grasps, const RenderOptions& options = {},
                    const std::vector<std::uint8_t>* observed = nullptr);

/// The same for bare points (no colours, normals or viewpoint).
void WriteGraspsPng(const std::string& path, PointsView points, const std::vector<DrawnGrasp>& grasps,
                    const RenderOptions& options = {}, const std::vector<std::uint8_t>* observed = nullptr);

}  // namespace graspeval::pipeline
