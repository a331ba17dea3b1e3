// The real CT (TPTBox L3, /work/shared/data/ct/tptbox-L3): its direction matrix permutes the
// axes, so only code that honours the geometry finds the arch posterior to the body.
#include "lamina/volume/volume_io.hpp"

#include <gtest/gtest.h>

#include <filesystem>

namespace lamina::volume {
namespace {
namespace fs = std::filesystem;

const std::string kDir = std::string(LAMINA_SOURCE_DIR) + "/../shared/data/ct/tptbox-L3";

// Physical centroid of the voxels carrying `label`.
Eigen::Vector3d centroid_of_label(const imaging::Volume& labels, int label, std::size_t* count) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  std::size_t n = 0;
  const auto& d = labels.dims();
  for (std::uint32_t k = 0; k < d[2]; ++k)
    for (std::uint32_t j = 0; j < d[1]; ++j)
      for (std::uint32_t i = 0; i < d[0]; ++i)
        if (labels(i, j, k) == label) {
          sum += labels.index_to_physical(Eigen::Vector3d(i, j, k));
          ++n;
        }
  *count = n;
  return n ? Eigen::Vector3d(sum / static_cast<double>(n)) : sum;
}

TEST(RealCt, ArchIsPosteriorToBodyInPhysicalCoordinates) {
  const std::string ct = kDir + "/sub-ct_label-22_ct.nii.gz";
  const std::string sub = kDir + "/sub-ct_seg-subreg_label-22_msk.nii.gz";
  if (!fs::exists(ct) || !fs::exists(sub)) GTEST_SKIP() << "real CT not present at " << kDir;

  LoadReport report;
  const imaging::Volume v = load_volume(ct, LoadOptions{}, &report);
  EXPECT_EQ((imaging::Dims{73, 47, 73}), v.dims()) << "README: 73 x 47 x 73";
  EXPECT_NEAR(v.spacing_mm().x(), 1.5, 1e-3);
  EXPECT_LT(v.intensity_range().min, -900);
  EXPECT_GT(v.intensity_range().max, 1500);
  // The direction is a permutation, not the identity (what makes this a test at all).
  EXPECT_LT(std::abs(v.direction()(0, 0)), 0.5);

  const imaging::Volume labels = load_volume(sub);
  ASSERT_EQ(labels.dims(), v.dims());
  EXPECT_TRUE(labels.T_image_voxel().isApprox(v.T_image_voxel(), 1e-4));
  std::size_t n_arch = 0, n_body = 0;
  const Eigen::Vector3d arch = centroid_of_label(labels, 41, &n_arch);
  const Eigen::Vector3d body = centroid_of_label(labels, 50, &n_body);
  ASSERT_GT(n_arch, 100u);
  ASSERT_GT(n_body, 100u);
  // LPS: +y is posterior. The arch lies well behind the body (tens of mm in a lumbar spine),
  // and roughly at the same height and on the midline.
  EXPECT_GT(arch.y() - body.y(), 15.0)
      << "arch " << arch.transpose() << " body " << body.transpose();
  EXPECT_LT(std::abs(arch.x() - body.x()), 10.0);
  EXPECT_LT(std::abs(arch.z() - body.z()), 20.0);
  // In voxel index terms the separation is NOT along the third axis (README: i runs posterior).
  const Eigen::Vector3d d_index = v.physical_to_index(arch) - v.physical_to_index(body);
  EXPECT_GT(std::abs(d_index.x()), std::abs(d_index.z()));
}

}  // namespace
}  // namespace lamina::volume
