#include "lamina/volume/volume_io.hpp"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

namespace lamina::volume {
namespace {
namespace fs = std::filesystem;
using imaging::Volume;

Eigen::Matrix3d oblique() {
  return (Eigen::AngleAxisd(0.3, Eigen::Vector3d(0.2, -1, 0.5).normalized()) *
          Eigen::AngleAxisd(0.9, Eigen::Vector3d::UnitZ()))
      .toRotationMatrix();
}

Volume test_volume(const Eigen::Matrix3d& direction = oblique(), imaging::Dims dims = {7, 6, 5},
                   const Eigen::Vector3d& spacing_mm = {0.3125, 0.7, 1.25}) {
  Volume v(dims, spacing_mm, {-12.5, 30.125, 101.75}, direction);
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> u(-1024, 3071);
  for (std::size_t n = 0; n < v.voxel_count(); ++n) v.data()[n] = static_cast<std::int16_t>(u(rng));
  v.data()[0] = -32768;
  v.data()[1] = 32767;
  return v;
}

class VolumeIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(::testing::TempDir()) /
           ("lamina_volume_io_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (std::getenv("LAMINA_KEEP_TEST_FILES") == nullptr) fs::remove_all(dir_);
  }

  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  // Expects load_volume to throw VolumeError mentioning every needle and the path.
  static void expect_error(const std::string& p, const std::vector<std::string>& needles,
                           const LoadOptions& options = {}) {
    try {
      load_volume(p, options);
      ADD_FAILURE() << "loaded " << p << " without error";
    } catch (const VolumeError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(p), std::string::npos) << msg;
      EXPECT_EQ(msg.find('\n'), std::string::npos) << "multi-line: " << msg;
      for (const auto& n : needles) EXPECT_NE(msg.find(n), std::string::npos) << msg;
    } catch (const std::exception& e) {
      ADD_FAILURE() << "wrong exception type: " << e.what();
    }
  }

  static void write_file(const std::string& p, const std::string& header,
                         std::size_t data_bytes = 0) {
    std::ofstream out(p, std::ios::binary);
    out << header;
    const std::string data(data_bytes, '\x01');
    out << data;
  }

  static void truncate_to_half(const std::string& p) {
    const auto size = fs::file_size(p);
    fs::resize_file(p, size / 2);
  }

  fs::path dir_;
};

void expect_same_voxels(const Volume& a, const Volume& b) {
  ASSERT_EQ(a.dims(), b.dims());
  EXPECT_EQ(a.voxels(), b.voxels());
  EXPECT_EQ(a.checksum(), b.checksum());
}

TEST_F(VolumeIoTest, RoundTripNrrdAndMetaImageKeepGeometryExactly) {
  const Volume v = test_volume();
  for (const std::string name : {"v.nrrd", "v.mha", "v.nhdr", "v.mhd"}) {
    SCOPED_TRACE(name);
    save_volume(v, path(name));
    LoadReport report;
    const Volume r = load_volume(path(name), LoadOptions{}, &report);
    expect_same_voxels(v, r);
    EXPECT_EQ(report.source_pixel_type, "short");
    // NRRD stores spacing * direction ("space directions"), so spacing comes back as a norm:
    // equal to the last bit or two, not bit for bit. MetaImage is bit-exact.
    for (int a = 0; a < 3; ++a) {
      EXPECT_NEAR(r.spacing_mm()[a], v.spacing_mm()[a], 4e-16 * v.spacing_mm()[a]);
      EXPECT_EQ(r.origin_mm()[a], v.origin_mm()[a]);
    }
    EXPECT_LT((r.direction() - v.direction()).cwiseAbs().maxCoeff(), 1e-15);
  }
}

TEST_F(VolumeIoTest, RoundTripNiftiKeepsGeometryToFloatPrecision) {
  const Volume v = test_volume();
  for (const std::string name : {"v.nii", "v.nii.gz"}) {
    SCOPED_TRACE(name);
    save_volume(v, path(name));
    const Volume r = load_volume(path(name));
    expect_same_voxels(v, r);
    // NIfTI stores the geometry in float32.
    EXPECT_LT((r.spacing_mm() - v.spacing_mm()).norm(), 1e-5);
    EXPECT_LT((r.origin_mm() - v.origin_mm()).norm(), 1e-4);
    EXPECT_LT((r.direction() - v.direction()).cwiseAbs().maxCoeff(), 1e-5);
    // Exactly representable geometry with an axis permutation comes back exactly.
    Eigen::Matrix3d perm;
    perm << 0, 0, 1, -1, 0, 0, 0, -1, 0;
    const Volume p = test_volume(perm, {7, 6, 5}, {0.3125, 0.75, 1.25});
    save_volume(p, path("p_" + name));
    const Volume rp = load_volume(path("p_" + name));
    expect_same_voxels(p, rp);
    EXPECT_EQ(rp.direction(), perm);
    EXPECT_EQ(rp.spacing_mm(), p.spacing_mm());
    EXPECT_EQ(rp.origin_mm(), p.origin_mm());
  }
}

TEST_F(VolumeIoTest, DicomSeriesRoundTrip) {
  const Volume v = test_volume();
  save_dicom_series(v, path("dicom"));
  LoadReport report;
  std::vector<double> fractions;
  LoadOptions options;
  options.progress = [&](double f, const std::string&) { fractions.push_back(f); };
  const Volume r = load_volume(path("dicom"), options, &report);
  expect_same_voxels(v, r);
  EXPECT_EQ(report.format, VolumeFormat::kDicomSeries);
  EXPECT_EQ(report.file_count, 5u);
  EXPECT_LT((r.spacing_mm() - v.spacing_mm()).norm(), 1e-5);
  EXPECT_LT((r.origin_mm() - v.origin_mm()).norm(), 1e-4);
  EXPECT_LT((r.direction() - v.direction()).cwiseAbs().maxCoeff(), 1e-5);
  ASSERT_FALSE(fractions.empty());
  EXPECT_DOUBLE_EQ(fractions.back(), 1.0);
  EXPECT_TRUE(std::is_sorted(fractions.begin(), fractions.end()));
}

// fuzz_volume_dicom reads with GDCM in its own process; what it reads must be what the shipped
// reader (GDCM's first parse in a child process) reads.
TEST_F(VolumeIoTest, DicomReadInProcessIsTheSameVolume) {
  const Volume v = test_volume();
  save_dicom_series(v, path("dicom"));
  LoadOptions in_process;
  in_process.dicom_parse_in_child = false;
  const Volume a = load_volume(path("dicom"), in_process);
  const Volume b = load_volume(path("dicom"));
  expect_same_voxels(a, b);
  EXPECT_EQ(a.origin_mm(), b.origin_mm());
  EXPECT_EQ(a.spacing_mm(), b.spacing_mm());
  expect_same_voxels(v, a);
}

TEST_F(VolumeIoTest, DicomSlicesAreSortedByPositionNotFileName) {
  // Reverse the file names: slice 1 gets the last name. Geometry must not change.
  const Volume v = test_volume(Eigen::Matrix3d::Identity());
  save_dicom_series(v, path("dicom"));
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(path("dicom"))) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  for (std::size_t i = 0; i < files.size(); ++i) {
    fs::rename(files[i], path("dicom/tmp_" + std::to_string(files.size() - i) + ".dcm"));
  }
  const Volume r = load_volume(path("dicom"));
  expect_same_voxels(v, r);
  EXPECT_LT((r.origin_mm() - v.origin_mm()).norm(), 1e-4);
}

TEST_F(VolumeIoTest, MissingPath) {
  expect_error(path("nope.nrrd"), {"no such file"});
  expect_error(path("nope_folder"), {"no such file"});
  EXPECT_THROW(load_volume(""), VolumeError);
}

TEST_F(VolumeIoTest, EmptyFolder) {
  fs::create_directories(path("empty"));
  expect_error(path("empty"), {"empty folder"});
}

TEST_F(VolumeIoTest, FolderWithoutDicom) {
  fs::create_directories(path("notdicom"));
  write_file(path("notdicom/readme.txt"), "hello");
  expect_error(path("notdicom"), {"readme.txt", "not a DICOM file"});
}

TEST_F(VolumeIoTest, TwoDicomSeriesInOneFolderAreRefusedUnlessChosen) {
  DicomSeriesWriteOptions a;
  a.series_instance_uid = "2.25.1111";
  a.file_prefix = "a";
  DicomSeriesWriteOptions b;
  b.series_instance_uid = "2.25.2222";
  b.file_prefix = "b";
  b.series_number = 2;
  const Volume va = test_volume();
  Volume vb = test_volume();
  vb.data()[5] = 77;
  save_dicom_series(va, path("two"), a);
  save_dicom_series(vb, path("two"), b);
  expect_error(path("two"), {"2 DICOM series", "2.25.1111", "2.25.2222"});
  EXPECT_EQ(list_dicom_series(path("two")).size(), 2u);
  LoadOptions choose;
  choose.dicom_series_uid = "2.25.2222";
  LoadReport report;
  const Volume r = load_volume(path("two"), choose, &report);
  expect_same_voxels(vb, r);
  EXPECT_EQ(report.dicom_series_uid.rfind("2.25.2222", 0), 0u);
  choose.dicom_series_uid = "2.25.3333";
  expect_error(path("two"), {"no DICOM series '2.25.3333'"}, choose);
}

TEST_F(VolumeIoTest, DicomMissingSliceIsRefused) {
  save_dicom_series(test_volume(Eigen::Matrix3d::Identity(), {5, 4, 6}), path("gap"));
  fs::remove(path("gap/slice_00003.dcm"));
  expect_error(path("gap"), {"non-uniform slice spacing"});
}

TEST_F(VolumeIoTest, DicomSingleSliceIs2D) {
  save_dicom_series(test_volume(Eigen::Matrix3d::Identity(), {5, 4, 1}), path("one"));
  expect_error(path("one"), {"2-D"});
}

TEST_F(VolumeIoTest, TruncatedFiles) {
  const Volume v = test_volume(Eigen::Matrix3d::Identity(), {40, 30, 20});
  for (const std::string name : {"t.nii.gz", "t.nrrd", "t.nii", "t.mha"}) {
    SCOPED_TRACE(name);
    save_volume(v, path(name));
    truncate_to_half(path(name));
    expect_error(path(name), {});
  }
  // A truncated DICOM slice inside a series.
  save_dicom_series(v, path("dicom"));
  fs::resize_file(path("dicom/slice_00004.dcm"), fs::file_size(path("dicom/slice_00004.dcm")) / 2);
  EXPECT_THROW(load_volume(path("dicom")), VolumeError);
}

TEST_F(VolumeIoTest, CorruptHeaders) {
  write_file(path("c.nrrd"), "this is not a nrrd header\n\x01\x02\x03");
  expect_error(path("c.nrrd"), {"NRRD"});
  write_file(path("c.nii"), std::string(400, '\x7f'));
  expect_error(path("c.nii"), {"NIfTI"});
  write_file(path("c.nii.gz"), "not gzip at all");
  expect_error(path("c.nii.gz"), {"NIfTI"});
  write_file(path("c.mha"), "ObjectType = Image\nNDims = banana\n");
  expect_error(path("c.mha"), {});
  write_file(path("empty.nrrd"), "");
  expect_error(path("empty.nrrd"), {"empty"});
}

TEST_F(VolumeIoTest, WrongOrUnknownExtension) {
  write_file(path("v.xyz"), "whatever");
  expect_error(path("v.xyz"), {"unknown", ".xyz"});
  write_file(path("v.dcm"), "whatever");
  expect_error(path("v.dcm"), {"single DICOM file"});
  // A valid NRRD under a NIfTI name is not silently accepted.
  save_volume(test_volume(), path("real.nrrd"));
  fs::copy_file(path("real.nrrd"), path("fake.nii"));
  expect_error(path("fake.nii"), {"NIfTI"});
  EXPECT_THROW(save_volume(test_volume(), path("out.png")), VolumeError);
}

TEST_F(VolumeIoTest, TwoDimensionalImages) {
  write_file(path("flat.mha"),
             "ObjectType = Image\nNDims = 2\nDimSize = 4 3\nElementSpacing = 1 1\n"
             "ElementType = MET_SHORT\nElementDataFile = LOCAL\n",
             4 * 3 * 2);
  expect_error(path("flat.mha"), {"2-D"});
  write_file(path("slice.mha"),
             "ObjectType = Image\nNDims = 3\nDimSize = 4 3 1\nElementSpacing = 1 1 1\n"
             "ElementType = MET_SHORT\nElementDataFile = LOCAL\n",
             4 * 3 * 2);
  expect_error(path("slice.mha"), {"2-D"});
}

TEST_F(VolumeIoTest, ZeroOrNegativeSpacing) {
  write_file(path("zero.mha"),
             "ObjectType = Image\nNDims = 3\nDimSize = 4 3 2\nElementSpacing = 1 0 1\n"
             "ElementType = MET_SHORT\nElementDataFile = LOCAL\n",
             4 * 3 * 2 * 2);
  expect_error(path("zero.mha"), {"spacing"});
  write_file(path("zero.nrrd"),
             "NRRD0004\ntype: short\ndimension: 3\nsizes: 4 3 2\nspacings: 1 0 1\n"
             "encoding: raw\nendian: little\n\n",
             4 * 3 * 2 * 2);
  expect_error(path("zero.nrrd"), {"spacing"});
}

TEST_F(VolumeIoTest, UnsupportedPixelTypes) {
  write_file(path("rgb.nrrd"),
             "NRRD0004\ntype: uint8\ndimension: 4\nsizes: 3 4 3 2\n"
             "kinds: RGB-color domain domain domain\nencoding: raw\n\n",
             3 * 4 * 3 * 2);
  expect_error(path("rgb.nrrd"), {"unsupported pixel type", "rgb"});
  write_file(path("rgb.mha"),
             "ObjectType = Image\nNDims = 3\nDimSize = 4 3 2\nElementSpacing = 1 1 1\n"
             "ElementNumberOfChannels = 3\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n",
             4 * 3 * 2 * 3);
  expect_error(path("rgb.mha"), {"unsupported pixel type"});
}

TEST_F(VolumeIoTest, FloatVoxelsAreRoundedAndClampedWithAWarning) {
  const float values[8] = {1.4f, -2.6f, 40000.f, -50000.f, 2.5f, 0.f, 100.f, -1000.f};
  {
    std::ofstream out(path("f.mha"), std::ios::binary);
    out << "ObjectType = Image\nNDims = 3\nDimSize = 2 2 2\nElementSpacing = 1 1 1\n"
           "ElementByteOrderMSB = False\nElementType = MET_FLOAT\nElementDataFile = LOCAL\n";
    out.write(reinterpret_cast<const char*>(values), sizeof values);
  }
  std::vector<std::string> warnings;
  LoadOptions options;
  options.warning = [&](const std::string& w) { warnings.push_back(w); };
  LoadReport report;
  const Volume v = load_volume(path("f.mha"), options, &report);
  EXPECT_EQ(report.source_pixel_type, "float");
  const lamina::imaging::VoxelBuffer expected = {1, -3, 32767, -32768, 2, 0, 100, -1000};
  EXPECT_EQ(v.voxels(), expected);  // 2.5 rounds to even
  ASSERT_EQ(warnings.size(), 2u);
  EXPECT_NE(warnings[0].find("rounded"), std::string::npos) << warnings[0];
  EXPECT_NE(warnings[1].find("clamped"), std::string::npos) << warnings[1];
  EXPECT_EQ(report.warnings, warnings);
}

TEST_F(VolumeIoTest, SmallIntegerTypesLoadWithoutWarning) {
  write_file(path("u8.nrrd"),
             "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4 3 2\nencoding: raw\n\n", 24);
  std::vector<std::string> warnings;
  LoadOptions options;
  options.warning = [&](const std::string& w) { warnings.push_back(w); };
  const Volume v = load_volume(path("u8.nrrd"), options);
  EXPECT_EQ(v.intensity_range().min, 1);
  EXPECT_EQ(v.intensity_range().max, 1);
  EXPECT_TRUE(warnings.empty());
}

TEST_F(VolumeIoTest, FormatFromPath) {
  EXPECT_EQ(format_from_path("a/B.NII.GZ"), VolumeFormat::kNiftiGz);
  EXPECT_EQ(format_from_path("a.nii"), VolumeFormat::kNifti);
  EXPECT_EQ(format_from_path("a.nhdr"), VolumeFormat::kNrrd);
  EXPECT_EQ(format_from_path("a.mhd"), VolumeFormat::kMetaImage);
  EXPECT_EQ(format_from_path(dir_.string()), VolumeFormat::kDicomSeries);
  EXPECT_THROW(format_from_path("a.gz"), VolumeError);
}

}  // namespace
}  // namespace lamina::volume
