#include "lamina/imaging/phantom.hpp"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <vector>

#include "lamina/core/errors.hpp"

namespace lamina::imaging {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Lamina surface parameters (frame A, mm). Upper: a gentle dome, tilted cranio-caudally the
// way laminae shingle; thickness varies smoothly within [t0 - ta, t0 + ta] = [2.5, 5.5] mm.
struct LaminaParams {
  double zu0 = 9.0, cx = 0.015, cy = 0.01, sy = 0.1;  // f = zu0 - cx x^2 - cy y^2 - sy y
  double t0 = 4.0, ta = 1.5, kx = kPi / 20.0, phase = 0.3, ky = kPi / 30.0;
  // t = t0 + ta sin(kx x + phase) cos(ky y)
};
constexpr LaminaParams kLamina{};

// Other anatomy (frame A, mm), kept clear of the default box by construction.
constexpr double kSpinousHalfWidth = 2.5, kSpinousYMin = -7.0, kSpinousYMax = 5.0;
constexpr double kSpinousTopZ = 20.0;
constexpr double kPedicleX = 14.0, kPedicleRx = 3.0, kPedicleRy = 4.5, kPedicleZMin = -16.0;
constexpr double kBodyRx = 20.0, kBodyRz = 16.0, kBodyZc = -31.0, kBodyHalfY = 13.0;
constexpr double kCanalRx = 9.0, kCanalRz = 6.5, kCanalZc = -5.0;
constexpr double kFlavumHalfX = 10.0, kFlavumHalfY = 12.0, kFlavumThickness = 2.5;
constexpr double kSoftRx = 29.5, kSoftRz = 32.0, kSoftZc = -8.0;
constexpr double kTextureCellMm = 0.8;
// Anatomy centre of the field of view, frame A.
const Eigen::Vector3d kFovCentreAnat(0.0, 0.0, -3.0);

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

double lattice_value(std::int64_t i, std::int64_t j, std::int64_t k, std::uint64_t seed) {
  std::uint64_t h = splitmix64(seed ^ 0x5851f42d4c957f2dULL);
  h = splitmix64(h ^ static_cast<std::uint64_t>(i));
  h = splitmix64(h ^ static_cast<std::uint64_t>(j));
  h = splitmix64(h ^ static_cast<std::uint64_t>(k));
  return static_cast<double>(h >> 11) * (1.0 / 9007199254740992.0);
}

double smooth(double t) { return t * t * (3.0 - 2.0 * t); }

double smoothstep(double a, double b, double x) {
  return smooth(std::clamp((x - a) / (b - a), 0.0, 1.0));
}

Eigen::Matrix4d make_T(const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.block<3, 3>(0, 0) = R;
  T.block<3, 1>(0, 3) = t;
  return T;
}

Eigen::Matrix4d rigid_inverse(const Eigen::Matrix4d& T) {
  const Eigen::Matrix3d Rt = T.block<3, 3>(0, 0).transpose();
  return make_T(Rt, -Rt * T.block<3, 1>(0, 3));
}

Eigen::Vector3d apply(const Eigen::Matrix4d& T, const Eigen::Vector3d& p) {
  return T.block<3, 3>(0, 0) * p + T.block<3, 1>(0, 3);
}

template <class F>
void parallel_for(std::uint32_t n, F&& body) {
  const unsigned hw = std::max(1u, std::thread::hardware_concurrency());
  const unsigned workers = std::min<unsigned>(std::min(hw, 8u), std::max<std::uint32_t>(n, 1));
  if (workers <= 1) {
    for (std::uint32_t k = 0; k < n; ++k) body(k);
    return;
  }
  std::vector<std::thread> threads;
  const std::uint32_t chunk = (n + workers - 1) / workers;
  for (unsigned w = 0; w < workers; ++w) {
    const std::uint32_t lo = w * chunk, hi = std::min(n, lo + chunk);
    if (lo >= hi) break;
    threads.emplace_back([lo, hi, &body] {
      for (std::uint32_t k = lo; k < hi; ++k) body(k);
    });
  }
  for (auto& t : threads) t.join();
}

nlohmann::json mat_json(const Eigen::MatrixXd& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < m.rows(); ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (int c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    rows.push_back(row);
  }
  return rows;
}

nlohmann::json vec_json(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

}  // namespace

// ---------------------------------------------------------------------------------------------

void PhantomOptions::validate() const {
  for (int a = 0; a < 3; ++a) {
    if (!(spacing_mm[a] > 0.0) || !std::isfinite(spacing_mm[a]) || spacing_mm[a] > 10.0) {
      throw core::InvalidArgument("phantom: spacing_mm must be in (0, 10] on every axis");
    }
    if (!(fov_mm[a] >= 2.0 * spacing_mm[a]) || !(fov_mm[a] <= 500.0)) {
      throw core::InvalidArgument("phantom: fov_mm must be >= 2 voxels and <= 500 mm per axis");
    }
  }
  if (!direction.allFinite() ||
      (direction.transpose() * direction - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() >
          1e-9) {
    throw core::InvalidArgument("phantom: direction must be orthonormal");
  }
  if (!(noise_sigma_hu >= 0.0) || !std::isfinite(noise_sigma_hu)) {
    throw core::InvalidArgument("phantom: noise_sigma_hu must be >= 0");
  }
  if (!(blur_sigma_mm >= 0.0) || !(blur_sigma_mm <= 5.0)) {
    throw core::InvalidArgument("phantom: blur_sigma_mm must be in [0, 5]");
  }
  if (supersampling < 1 || supersampling > 8) {
    throw core::InvalidArgument("phantom: supersampling must be in 1..8");
  }
  const double voxels = (fov_mm.array() / spacing_mm.array()).prod();
  if (voxels > 4.0e8) {
    throw core::InvalidArgument("phantom: more than 4e8 voxels; increase spacing or reduce fov");
  }
}

Eigen::Vector3d parse_spacing_mm(const std::string& text) {
  std::vector<double> v;
  std::stringstream s(text);
  std::string item;
  while (std::getline(s, item, ',')) {
    try {
      std::size_t used = 0;
      v.push_back(std::stod(item, &used));
      if (item.find_first_not_of(" \t", used) != std::string::npos) throw core::InvalidArgument("");
    } catch (const std::exception&) {
      throw core::InvalidArgument("spacing '" + text + "': '" + item + "' is not a number");
    }
  }
  if (v.size() == 1) v = {v[0], v[0], v[0]};
  if (v.size() != 3) {
    throw core::InvalidArgument("spacing '" + text + "': give one value or three (sx,sy,sz)");
  }
  const Eigen::Vector3d out(v[0], v[1], v[2]);
  if (!(out.minCoeff() > 0.0)) throw core::InvalidArgument("spacing '" + text + "' must be > 0");
  return out;
}

Eigen::Matrix3d rotation_about_axis(const Eigen::Vector3d& axis, double angle_deg) {
  if (!(axis.norm() > 0.0)) throw core::InvalidArgument("rotation axis must be non-zero");
  return Eigen::AngleAxisd(angle_deg * kPi / 180.0, axis.normalized()).toRotationMatrix();
}

const char* to_string(Region region) {
  switch (region) {
    case Region::kAir:
      return "air";
    case Region::kSoft:
      return "soft";
    case Region::kFlavum:
      return "flavum";
    case Region::kCanal:
      return "canal";
    case Region::kCancellous:
      return "cancellous";
    case Region::kCortical:
      return "cortical";
    case Region::kBlock:
      return "block";
    case Region::kBall:
      return "ball";
  }
  return "unknown";
}

// ---------------------------------------------------------------------------------------------

PhantomModel::PhantomModel(const PhantomOptions& options) : options_(options) {
  options_.validate();
  // A -> I: x_A = +x (left), y_A = -z (inferior), z_A = +y (posterior); the anatomy origin is
  // placed off the image origin so that origin mistakes show.
  Eigen::Matrix3d R_image_anat;
  R_image_anat << 1, 0, 0,  //
      0, 0, 1,              //
      0, -1, 0;
  T_image_anat_ = make_T(R_image_anat, Eigen::Vector3d(12.5, -20.0, 35.0));
  T_anat_image_ = rigid_inverse(T_image_anat_);

  // Registration block: lateral-posterior of the left lamina, rotated 10 degrees about z_A.
  T_anat_markerR_ = make_T(rotation_about_axis(Eigen::Vector3d::UnitZ(), 10.0),
                           Eigen::Vector3d(15.5, -10.0, 11.0));
  T_markerR_anat_ = rigid_inverse(T_anat_markerR_);
  T_image_markerR_ = T_image_anat_ * T_anat_markerR_;
  // Six balls, three layers (z = 2, 5.5, 9 mm), no symmetry: all pairwise distances differ.
  // Chosen so that sorted pairwise distances differ by >= 0.39 mm (and are >= 4 mm), which
  // makes matching by distance pattern unambiguous.
  balls_marker_ = {Eigen::Vector3d(1.5, 17.0, 2.0), Eigen::Vector3d(8.0, 3.0, 2.0),
                   Eigen::Vector3d(3.0, 5.0, 5.5),  Eigen::Vector3d(8.5, 15.5, 5.5),
                   Eigen::Vector3d(6.0, 1.5, 9.0),  Eigen::Vector3d(2.0, 1.5, 9.0)};
  for (std::size_t b = 0; b < 6; ++b) balls_anat_[b] = apply(T_anat_markerR_, balls_marker_[b]);

  const Eigen::Vector3d centre_image = apply(T_image_anat_, kFovCentreAnat);
  Eigen::Vector3d half_extent_index;
  for (int a = 0; a < 3; ++a) {
    dims_[a] = static_cast<std::uint32_t>(
        std::max(2.0, std::round(options_.fov_mm[a] / options_.spacing_mm[a])));
    half_extent_index[a] = 0.5 * (dims_[a] - 1);
  }
  origin_mm_ =
      centre_image - options_.direction * options_.spacing_mm.asDiagonal() * half_extent_index;
}

double PhantomModel::upper_surface_z(double x, double y) const {
  const auto& L = kLamina;
  return L.zu0 - L.cx * x * x - L.cy * y * y - L.sy * y;
}

double PhantomModel::lamina_thickness_mm(double x, double y) const {
  const auto& L = kLamina;
  return L.t0 + L.ta * std::sin(L.kx * x + L.phase) * std::cos(L.ky * y);
}

double PhantomModel::lower_surface_z(double x, double y) const {
  return upper_surface_z(x, y) - lamina_thickness_mm(x, y);
}

bool PhantomModel::lamina_exists_at(double x, double y) const {
  return std::abs(x) <= lamina_half_width_mm() && std::abs(y) <= lamina_half_length_mm();
}

Eigen::Vector3d PhantomModel::anat_to_image(const Eigen::Vector3d& p) const {
  return apply(T_image_anat_, p);
}

Eigen::Vector3d PhantomModel::image_to_anat(const Eigen::Vector3d& p) const {
  return apply(T_anat_image_, p);
}

Eigen::Vector3d PhantomModel::up_direction_image() const { return T_image_anat_.block<3, 1>(0, 2); }

std::array<Eigen::Vector3d, 6> PhantomModel::ball_centres_image_mm() const {
  std::array<Eigen::Vector3d, 6> out;
  for (std::size_t b = 0; b < 6; ++b) out[b] = anat_to_image(balls_anat_[b]);
  return out;
}

Eigen::Matrix4d PhantomModel::T_image_voxel() const {
  return make_T(options_.direction * options_.spacing_mm.asDiagonal(), origin_mm_);
}

Region PhantomModel::classify(const Eigen::Vector3d& p) const {
  const double x = p.x(), y = p.y(), z = p.z();
  const double r_ball2 = 0.25 * ball_diameter_mm() * ball_diameter_mm();

  // Registration block and its balls (cheap reject: the block is at x_A > 11).
  if (x > 10.0) {
    for (const auto& b : balls_anat_) {
      if ((p - b).squaredNorm() <= r_ball2) return Region::kBall;
    }
    const Eigen::Vector3d q = apply(T_markerR_anat_, p);
    const Eigen::Vector3d s = block_size_mm();
    if (q.x() >= 0 && q.y() >= 0 && q.z() >= 0 && q.x() <= s.x() && q.y() <= s.y() &&
        q.z() <= s.z()) {
      return Region::kBlock;
    }
  }

  const double ax = std::abs(x), ay = std::abs(y);
  const double ct = cortical_thickness_mm();
  // Lamina: between the two analytic surfaces. The shell distance is the vertical distance
  // scaled by the surface slope (distance along the normal to first order).
  if (ax <= lamina_half_width_mm() && ay <= lamina_half_length_mm() && z > -4.0 && z < 12.0) {
    const double f = upper_surface_z(x, y);
    if (z <= f) {
      const double t = lamina_thickness_mm(x, y);
      const double g = f - t;
      if (z >= g) {
        const auto& L = kLamina;
        const double fx = -2.0 * L.cx * x, fy = -2.0 * L.cy * y - L.sy;
        const double tx = L.ta * L.kx * std::cos(L.kx * x + L.phase) * std::cos(L.ky * y);
        const double ty = -L.ta * L.ky * std::sin(L.kx * x + L.phase) * std::sin(L.ky * y);
        const double du = (f - z) / std::sqrt(1.0 + fx * fx + fy * fy);
        const double dl = (z - g) / std::sqrt(1.0 + (fx - tx) * (fx - tx) + (fy - ty) * (fy - ty));
        const double d =
            std::min({du, dl, lamina_half_width_mm() - ax, lamina_half_length_mm() - ay});
        return d < ct ? Region::kCortical : Region::kCancellous;
      }
    }
  }
  // Spinous process: a midline plate rising from the lamina (merges into it below).
  if (ax <= kSpinousHalfWidth && y >= kSpinousYMin && y <= kSpinousYMax && z <= kSpinousTopZ &&
      z >= upper_surface_z(x, y) - 1.0) {
    const double d =
        std::min({kSpinousHalfWidth - ax, y - kSpinousYMin, kSpinousYMax - y, kSpinousTopZ - z});
    return d < ct ? Region::kCortical : Region::kCancellous;
  }
  // Pedicles: elliptic columns from the vertebral body up into the lateral lamina.
  for (const double side : {-1.0, 1.0}) {
    const double ex = (x - side * kPedicleX) / kPedicleRx, ey = y / kPedicleRy;
    const double q = ex * ex + ey * ey;
    if (q <= 1.0 && z >= kPedicleZMin && z <= lower_surface_z(side * kPedicleX, y) + 0.5) {
      const double d = (1.0 - std::sqrt(q)) * std::min(kPedicleRx, kPedicleRy);
      return d < ct ? Region::kCortical : Region::kCancellous;
    }
  }
  // Vertebral body: elliptic cylinder along y_A with end plates.
  {
    const double ex = x / kBodyRx, ez = (z - kBodyZc) / kBodyRz;
    const double q = ex * ex + ez * ez;
    if (q <= 1.0 && ay <= kBodyHalfY) {
      const double d = std::min((1.0 - std::sqrt(q)) * kBodyRz, kBodyHalfY - ay);
      return d < ct ? Region::kCortical : Region::kCancellous;
    }
  }
  {
    const double ex = x / kCanalRx, ez = (z - kCanalZc) / kCanalRz;
    if (ex * ex + ez * ez <= 1.0) return Region::kCanal;
  }
  if (ax <= kFlavumHalfX && ay <= kFlavumHalfY && z < 8.0) {
    const double g = lower_surface_z(x, y);
    if (z < g && z >= g - kFlavumThickness) return Region::kFlavum;
  }
  {
    const double ex = x / kSoftRx, ez = (z - kSoftZc) / kSoftRz;
    if (ex * ex + ez * ez <= 1.0) return Region::kSoft;
  }
  return Region::kAir;
}

Region PhantomModel::region_at_anat(const Eigen::Vector3d& p_anat_mm) const {
  return classify(p_anat_mm);
}

Region PhantomModel::region_at_image(const Eigen::Vector3d& p_image_mm) const {
  return classify(image_to_anat(p_image_mm));
}

double PhantomModel::cancellous_hu(const Eigen::Vector3d& p) const {
  // Value noise on a 0.8 mm lattice, thresholded softly: pores and trabeculae.
  const Eigen::Vector3d c = p / kTextureCellMm;
  const double fx = std::floor(c.x()), fy = std::floor(c.y()), fz = std::floor(c.z());
  const auto i = static_cast<std::int64_t>(fx), j = static_cast<std::int64_t>(fy),
             k = static_cast<std::int64_t>(fz);
  const double u = smooth(c.x() - fx), v = smooth(c.y() - fy), w = smooth(c.z() - fz);
  const std::uint64_t s = options_.seed;
  double acc = 0.0;
  for (int dk = 0; dk < 2; ++dk)
    for (int dj = 0; dj < 2; ++dj)
      for (int di = 0; di < 2; ++di) {
        const double wt = (di ? u : 1 - u) * (dj ? v : 1 - v) * (dk ? w : 1 - w);
        acc += wt * lattice_value(i + di, j + dj, k + dk, s);
      }
  return PhantomIntensities::kCancellousMin +
         (PhantomIntensities::kCancellousMax - PhantomIntensities::kCancellousMin) *
             smoothstep(0.3, 0.7, acc);
}

double PhantomModel::hu_at_anat(const Eigen::Vector3d& p) const {
  switch (classify(p)) {
    case Region::kAir:
      return PhantomIntensities::kAir;
    case Region::kSoft:
      return PhantomIntensities::kSoft;
    case Region::kFlavum:
      return PhantomIntensities::kFlavum;
    case Region::kCanal:
      return PhantomIntensities::kCanal;
    case Region::kCancellous:
      return cancellous_hu(p);
    case Region::kCortical:
      return PhantomIntensities::kCortical;
    case Region::kBlock:
      return PhantomIntensities::kBlock;
    case Region::kBall:
      return PhantomIntensities::kBall;
  }
  return PhantomIntensities::kAir;
}

BoundingBox PhantomModel::default_box() const {
  const double xs = 3.5, xe = 10.0, ys = -6.0, ye = 6.0;
  double zmin = std::numeric_limits<double>::infinity();
  double zmax = -zmin;
  for (double x = xs; x <= xe + 1e-9; x += 0.25) {
    for (double y = ys; y <= ye + 1e-9; y += 0.25) {
      zmin = std::min(zmin, lower_surface_z(x, y));
      zmax = std::max(zmax, upper_surface_z(x, y));
    }
  }
  BoundingBox box;
  box.box_id = "lamina";
  // Rounded outward to 0.1 mm so the file reads well; margins stay >= 3 mm.
  box.bounds_mm = {xs,
                   xe,
                   ys,
                   ye,
                   std::floor((zmin - 3.0) * 10.0) / 10.0,
                   std::ceil((zmax + 3.0) * 10.0) / 10.0};
  box.T_image_box = T_image_anat_;  // box coordinates are frame A
  return box;
}

std::string PhantomModel::ground_truth_json() const {
  using nlohmann::json;
  const auto& L = kLamina;
  json j;
  j["format"] = "lamina-phantom-ground-truth/1";
  j["units"] = "mm, HU";
  j["frames"] = {
      {"image", "physical image frame I, LPS, ITK convention"},
      {"anat", "phantom anatomical frame A: +x left, +y inferior, +z posterior (lamina normal)"},
      {"markerR", "registration block marker frame M_R"}};
  j["options"] = {{"spacing_mm", vec_json(options_.spacing_mm)},
                  {"direction", mat_json(options_.direction)},
                  {"fov_mm", vec_json(options_.fov_mm)},
                  {"noise_sigma_hu", options_.noise_sigma_hu},
                  {"seed", options_.seed},
                  {"blur_sigma_mm", options_.blur_sigma_mm},
                  {"metal_streaks", options_.metal_streaks},
                  {"supersampling", options_.supersampling}};
  j["grid"] = {{"dims", {dims_[0], dims_[1], dims_[2]}},
               {"spacing_mm", vec_json(options_.spacing_mm)},
               {"origin_mm", vec_json(origin_mm_)},
               {"direction", mat_json(options_.direction)},
               {"T_image_voxel", mat_json(T_image_voxel())}};
  j["T_image_anat"] = mat_json(T_image_anat_);
  j["lamina"] = {
      {"upper_surface", "z = zu0 - cx*x^2 - cy*y^2 - sy*y"},
      {"thickness", "t = t0 + ta*sin(kx*x + phase)*cos(ky*y)"},
      {"lower_surface", "z = upper - t"},
      {"frame", "anat"},
      {"params",
       {{"zu0", L.zu0},
        {"cx", L.cx},
        {"cy", L.cy},
        {"sy", L.sy},
        {"t0", L.t0},
        {"ta", L.ta},
        {"kx", L.kx},
        {"phase", L.phase},
        {"ky", L.ky}}},
      {"extent",
       {{"x_abs_max_mm", lamina_half_width_mm()}, {"y_abs_max_mm", lamina_half_length_mm()}}},
      {"thickness_range_mm", {L.t0 - L.ta, L.t0 + L.ta}},
      {"cortical_thickness_mm", cortical_thickness_mm()}};
  j["intensities_hu"] = {{"air", PhantomIntensities::kAir},
                         {"soft", PhantomIntensities::kSoft},
                         {"flavum", PhantomIntensities::kFlavum},
                         {"canal", PhantomIntensities::kCanal},
                         {"cancellous_min", PhantomIntensities::kCancellousMin},
                         {"cancellous_max", PhantomIntensities::kCancellousMax},
                         {"cortical", PhantomIntensities::kCortical},
                         {"block", PhantomIntensities::kBlock},
                         {"ball", PhantomIntensities::kBall}};
  json balls = json::array();
  const auto img = ball_centres_image_mm();
  for (std::size_t b = 0; b < 6; ++b) {
    balls.push_back(
        {{"index", b}, {"markerR_mm", vec_json(balls_marker_[b])}, {"image_mm", vec_json(img[b])}});
  }
  j["registration_block"] = {{"T_image_markerR", mat_json(T_image_markerR_)},
                             {"block_size_mm", vec_json(block_size_mm())},
                             {"ball_diameter_mm", ball_diameter_mm()},
                             {"balls", balls}};
  const BoundingBox box = default_box();
  j["default_box"] = json::parse(box_to_json(box));
  j["up_direction_image"] = vec_json(up_direction_image());
  return j.dump(2) + "\n";
}

// ---------------------------------------------------------------------------------------------
// Voxelisation

namespace {

void blur_axis(std::vector<float>& data, const Dims& dims, int axis, double sigma_vox) {
  if (sigma_vox < 0.05) return;
  const int radius = static_cast<int>(std::ceil(3.0 * sigma_vox));
  std::vector<float> kernel(2 * radius + 1);
  double sum = 0.0;
  for (int r = -radius; r <= radius; ++r) {
    kernel[r + radius] = static_cast<float>(std::exp(-0.5 * r * r / (sigma_vox * sigma_vox)));
    sum += kernel[r + radius];
  }
  for (auto& k : kernel) k = static_cast<float>(k / sum);
  const std::size_t nx = dims[0], ny = dims[1], nz = dims[2];
  const std::size_t n_axis = dims[axis];
  const std::size_t stride = axis == 0 ? 1 : (axis == 1 ? nx : nx * ny);
  // Lines are indexed by the two other axes; parallelise over the slowest of them.
  const std::uint32_t outer =
      axis == 2 ? static_cast<std::uint32_t>(ny) : static_cast<std::uint32_t>(nz);
  parallel_for(outer, [&](std::uint32_t o) {
    std::vector<float> line(n_axis);
    const std::size_t inner_count = axis == 0 ? ny : nx;
    for (std::size_t in = 0; in < inner_count; ++in) {
      std::size_t base;
      if (axis == 0)
        base = (o * ny + in) * nx;
      else if (axis == 1)
        base = o * nx * ny + in;
      else
        base = o * nx + in;
      for (std::size_t t = 0; t < n_axis; ++t) line[t] = data[base + t * stride];
      for (std::size_t t = 0; t < n_axis; ++t) {
        float acc = 0.f;
        for (int r = -radius; r <= radius; ++r) {
          const auto idx = static_cast<std::ptrdiff_t>(t) + r;
          const std::size_t c = static_cast<std::size_t>(
              std::clamp<std::ptrdiff_t>(idx, 0, static_cast<std::ptrdiff_t>(n_axis) - 1));
          acc += kernel[r + radius] * line[c];
        }
        data[base + t * stride] = acc;
      }
    }
  });
}

}  // namespace

Volume generate_phantom(const PhantomOptions& options) {
  return generate_phantom(PhantomModel(options));
}

Volume generate_phantom(const PhantomModel& model) {
  const PhantomOptions& o = model.options();
  const Dims dims = model.dims();
  const std::size_t nx = dims[0], ny = dims[1], nz = dims[2];
  const std::size_t n = nx * ny * nz;
  // Voxel index -> frame A, as one affine map.
  const Eigen::Matrix4d T_anat_voxel = model.T_image_anat().inverse() * model.T_image_voxel();
  const Eigen::Matrix3d A = T_anat_voxel.block<3, 3>(0, 0);
  const Eigen::Vector3d t = T_anat_voxel.block<3, 1>(0, 3);

  std::vector<std::uint8_t> labels(n);
  std::vector<float> values(n);
  // Pass 1: voxel centres.
  parallel_for(static_cast<std::uint32_t>(nz), [&](std::uint32_t k) {
    for (std::size_t j = 0; j < ny; ++j) {
      for (std::size_t i = 0; i < nx; ++i) {
        const Eigen::Vector3d p = A * Eigen::Vector3d(double(i), double(j), double(k)) + t;
        const std::size_t idx = (k * ny + j) * nx + i;
        labels[idx] = static_cast<std::uint8_t>(model.region_at_anat(p));
        values[idx] = static_cast<float>(model.hu_at_anat(p));
      }
    }
  });
  // Pass 2: partial volume where the tissue changes within a voxel's neighbourhood, and
  // around every ball (a 1 mm ball can fall between coarse voxel centres).
  std::vector<std::uint8_t> refine(n, 0);
  parallel_for(static_cast<std::uint32_t>(nz), [&](std::uint32_t k) {
    for (std::size_t j = 0; j < ny; ++j) {
      for (std::size_t i = 0; i < nx; ++i) {
        const std::size_t idx = (k * ny + j) * nx + i;
        const std::uint8_t l = labels[idx];
        bool edge = (i > 0 && labels[idx - 1] != l) || (i + 1 < nx && labels[idx + 1] != l) ||
                    (j > 0 && labels[idx - nx] != l) || (j + 1 < ny && labels[idx + nx] != l) ||
                    (k > 0 && labels[idx - nx * ny] != l) ||
                    (k + 1 < nz && labels[idx + nx * ny] != l);
        refine[idx] = edge ? 1 : 0;
      }
    }
  });
  const Eigen::Matrix3d voxel_from_anat = A.inverse();
  for (const auto& b_img : model.ball_centres_image_mm()) {
    const Eigen::Vector3d c = voxel_from_anat * (model.image_to_anat(b_img) - t);
    const Eigen::Vector3d r =
        (PhantomModel::ball_diameter_mm() * 0.5 + 0.1) * o.spacing_mm.cwiseInverse();
    std::int64_t lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::max<std::int64_t>(0, static_cast<std::int64_t>(std::floor(c[a] - r[a] - 1)));
      hi[a] = std::min<std::int64_t>(dims[a] - 1,
                                     static_cast<std::int64_t>(std::ceil(c[a] + r[a] + 1)));
    }
    for (std::int64_t k = lo[2]; k <= hi[2]; ++k)
      for (std::int64_t j = lo[1]; j <= hi[1]; ++j)
        for (std::int64_t i = lo[0]; i <= hi[0]; ++i) refine[(k * ny + j) * nx + i] = 1;
  }
  const int ss = o.supersampling;
  if (ss > 1) {
    parallel_for(static_cast<std::uint32_t>(nz), [&](std::uint32_t k) {
      for (std::size_t j = 0; j < ny; ++j) {
        for (std::size_t i = 0; i < nx; ++i) {
          const std::size_t idx = (k * ny + j) * nx + i;
          if (!refine[idx]) continue;
          double acc = 0.0;
          for (int c = 0; c < ss; ++c)
            for (int b = 0; b < ss; ++b)
              for (int a = 0; a < ss; ++a) {
                const Eigen::Vector3d q(i + (a + 0.5) / ss - 0.5, j + (b + 0.5) / ss - 0.5,
                                        k + (c + 0.5) / ss - 0.5);
                acc += model.hu_at_anat(A * q + t);
              }
          values[idx] = static_cast<float>(acc / (ss * ss * ss));
        }
      }
    });
  }
  // Scanner blur: an isotropic Gaussian in physical space is separable along any orthonormal
  // axes, so blurring along the voxel axes with sigma/spacing is right for oblique grids too.
  if (o.blur_sigma_mm > 0.0) {
    for (int a = 0; a < 3; ++a) blur_axis(values, dims, a, o.blur_sigma_mm / o.spacing_mm[a]);
  }
  // Metal streaks: radial +/- rays in the axial (image z) plane of each ball, decaying with
  // distance, the way beam hardening and photon starvation look around steel.
  if (o.metal_streaks) {
    const auto balls = model.ball_centres_image_mm();
    const Eigen::Matrix4d Tiv = model.T_image_voxel();
    parallel_for(static_cast<std::uint32_t>(nz), [&](std::uint32_t k) {
      for (std::size_t j = 0; j < ny; ++j) {
        for (std::size_t i = 0; i < nx; ++i) {
          const Eigen::Vector3d p =
              Tiv.block<3, 3>(0, 0) * Eigen::Vector3d(double(i), double(j), double(k)) +
              Tiv.block<3, 1>(0, 3);
          double add = 0.0;
          for (std::size_t b = 0; b < balls.size(); ++b) {
            const Eigen::Vector3d d = p - balls[b];
            const double r = std::hypot(d.x(), d.y());
            if (r < 0.6 || r > 25.0 || std::abs(d.z()) > 3.0) continue;
            const double theta = std::atan2(d.y(), d.x());
            add += 350.0 * std::cos(8.0 * theta + 0.7 * b) * std::exp(-(r - 0.5) / 5.0) *
                   std::exp(-0.5 * d.z() * d.z());
          }
          values[(k * ny + j) * nx + i] += static_cast<float>(add);
        }
      }
    });
  }
  // Noise (own Box-Muller on mt19937_64, one generator per slice seeded from the seed and the
  // slice index): identical output whatever the thread count.
  Volume vol(dims, o.spacing_mm, model.origin_mm(), o.direction);
  std::int16_t* out = vol.data();
  parallel_for(static_cast<std::uint32_t>(nz), [&](std::uint32_t k) {
    std::mt19937_64 rng(splitmix64(o.seed * 0x9e3779b97f4a7c15ULL + k + 1));
    const double to_unit = 1.0 / 18446744073709551616.0;
    bool have_spare = false;
    double spare = 0.0;
    const std::size_t begin = k * nx * ny, end = begin + nx * ny;
    for (std::size_t idx = begin; idx < end; ++idx) {
      double noise = 0.0;
      if (o.noise_sigma_hu > 0.0) {
        if (have_spare) {
          noise = spare;
          have_spare = false;
        } else {
          const double u1 = (static_cast<double>(rng()) + 1.0) * to_unit;  // (0, 1]
          const double u2 = static_cast<double>(rng()) * to_unit;
          const double mag = std::sqrt(-2.0 * std::log(u1));
          noise = mag * std::cos(2.0 * kPi * u2);
          spare = mag * std::sin(2.0 * kPi * u2);
          have_spare = true;
        }
        noise *= o.noise_sigma_hu;
      }
      const double v = std::nearbyint(values[idx] + noise);
      out[idx] = static_cast<std::int16_t>(std::clamp(v, -32768.0, 32767.0));
    }
  });
  return vol;
}

}  // namespace lamina::imaging
