#include "support/reference.hpp"

#include <limits>

#include <pcl/features/integral_image_normal.h>
#include <pcl/features/normal_3d_omp.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>

namespace graspeval::perception::internal {

struct PclReference::Impl {
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud{new pcl::PointCloud<pcl::PointXYZ>};
  pcl::PointCloud<pcl::Normal> normals;
  Eigen::Vector3f viewpoint = Eigen::Vector3f::Zero();
};

PclReference::PclReference(const Cloud& cloud) : impl_(new Impl) {
  auto& c = *impl_->cloud;
  c.resize(std::size_t(cloud.size()));
  bool dense = true;
  for (Eigen::Index i = 0; i < cloud.size(); ++i) {
    c[std::size_t(i)].x = float(cloud.points(0, i));
    c[std::size_t(i)].y = float(cloud.points(1, i));
    c[std::size_t(i)].z = float(cloud.points(2, i));
    dense = dense && cloud.points.col(i).allFinite();
  }
  if (cloud.organized()) { c.width = std::uint32_t(cloud.width); c.height = std::uint32_t(cloud.height); }
  else { c.width = std::uint32_t(cloud.size()); c.height = 1; }
  c.is_dense = dense;
  if (cloud.viewpoint) impl_->viewpoint = cloud.viewpoint->cast<float>();
}

PclReference::~PclReference() = default;

void PclReference::RunIntegral(IntegralMethod method, float smoothing_size, float max_depth_change) {
  pcl::IntegralImageNormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
  ne.setNormalEstimationMethod(method == IntegralMethod::kAverage3dGradient ? ne.AVERAGE_3D_GRADIENT : ne.COVARIANCE_MATRIX);
  ne.setMaxDepthChangeFactor(max_depth_change);
  ne.setNormalSmoothingSize(smoothing_size);
  ne.setInputCloud(impl_->cloud);
  ne.compute(impl_->normals);
}

void PclReference::RunKnn(int k, int threads) {
  pcl::NormalEstimationOMP<pcl::PointXYZ, pcl::Normal> ne(static_cast<unsigned>(threads));
  pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
  ne.setSearchMethod(tree);
  ne.setKSearch(k);
  ne.setViewPoint(impl_->viewpoint.x(), impl_->viewpoint.y(), impl_->viewpoint.z());
  ne.setInputCloud(impl_->cloud);
  ne.compute(impl_->normals);
}

Eigen::Matrix3Xd PclReference::Normals() const {
  Eigen::Matrix3Xd n(3, Eigen::Index(impl_->normals.size()));
  for (std::size_t i = 0; i < impl_->normals.size(); ++i)
    n.col(Eigen::Index(i)) << impl_->normals[i].normal_x, impl_->normals[i].normal_y, impl_->normals[i].normal_z;
  return n;
}

Eigen::VectorXd PclReference::Curvature() const {
  Eigen::VectorXd c(Eigen::Index(impl_->normals.size()));
  for (std::size_t i = 0; i < impl_->normals.size(); ++i) c[Eigen::Index(i)] = impl_->normals[i].curvature;
  return c;
}

bool PclLoadPcd(const std::string& path, Cloud* cloud) {
  pcl::PointCloud<pcl::PointXYZ> c;
  if (pcl::io::loadPCDFile(path, c) != 0) return false;
  cloud->points.resize(3, Eigen::Index(c.size()));
  for (std::size_t i = 0; i < c.size(); ++i) cloud->points.col(Eigen::Index(i)) << c[i].x, c[i].y, c[i].z;
  cloud->width = c.height > 1 ? int(c.width) : 0;
  cloud->height = c.height > 1 ? int(c.height) : 0;
  return true;
}

}  // namespace graspeval::perception::internal
