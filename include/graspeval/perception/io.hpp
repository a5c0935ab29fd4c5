// Readers and writers of point clouds, meshes and depth images.
//
// Every reader returns plain Eigen storage (graspeval::Cloud, graspeval::Mesh)
// and throws graspeval::IoError (a std::invalid_argument) on an unreadable,
// malformed, truncated or unsupported file, with a message "FILE:LINE: what"
// (text formats) or "FILE: field 'x': what" (headers, sidecars). Headers are validated against
// the file size before anything is allocated, so a header claiming billions of
// points is rejected, not allocated.
//
// Writers write to a temporary file beside the target and rename it into
// place when complete: a failed write never leaves a partial file, and an
// existing file is only replaced by a complete one.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include <Eigen/Core>

#include "graspeval/io_error.hpp"

#include "graspeval/cloud.hpp"
#include "graspeval/mesh.hpp"

namespace graspeval::perception {

/// PCD data encodings.
enum class PcdEncoding { kAscii, kBinary, kBinaryCompressed };

/// Reads a PCD file (v0.5-v0.7; DATA ascii, binary or binary_compressed).
/// Any field layout holding x, y and z (types F/I/U, sizes 1/2/4/8) is
/// accepted; normal_x normal_y normal_z and curvature are read when all
/// present, other fields are ignored. WIDTH x HEIGHT with HEIGHT > 1 gives an
/// organized cloud. NaN points are kept as NaN columns. VIEWPOINT (translation
/// part) sets Cloud::viewpoint.
Cloud ReadPcd(const std::string& path);

/// Reads the vertices of a PLY file (ascii, binary_little_endian,
/// binary_big_endian): x y z, and nx ny nz (or normal_x ..) when present.
/// Unorganized; viewpoint unset.
Cloud ReadPlyCloud(const std::string& path);

/// Reads plain text: one point a line, "x y z" or "x y z nx ny nz" separated
/// by spaces, tabs or commas; '#' starts a comment; blank lines are skipped.
/// Every point line must have the same number of values.
Cloud ReadXyz(const std::string& path);

/// Reads a cloud by extension: .pcd, .ply, .xyz/.txt/.pts/.csv (plain text).
Cloud ReadCloud(const std::string& path);

/// Reads a triangle mesh by extension: .ply (vertex + face), .obj (v, f with
/// v, v/vt, v//vn, v/vt/vn forms; negative indices; polygons fan-triangulated),
/// .stl (binary or ascii; identical vertices welded). Units as in the file.
Mesh ReadMesh(const std::string& path);

/// Writes x y z [normal_x normal_y normal_z curvature] (float32) as PCD.
/// An organized cloud keeps WIDTH/HEIGHT; Cloud::viewpoint goes to VIEWPOINT.
/// Normals and curvature are written when cloud.has_normals() (curvature NaN
/// when the cloud has none).
void WritePcd(const Cloud& cloud, const std::string& path, PcdEncoding encoding = PcdEncoding::kBinary);

/// Writes a binary little-endian PLY of the vertices (x y z, nx ny nz when the
/// cloud has normals, and red green blue when `colors` is given: 3 x size(),
/// 0-255).
void WritePly(const Cloud& cloud, const std::string& path,
              const Eigen::Matrix<std::uint8_t, 3, Eigen::Dynamic>* colors = nullptr);

}  // namespace graspeval::perception
