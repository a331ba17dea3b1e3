#include "lamina/registration/fiducials.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <sstream>

#include "lamina/registration/errors.hpp"

namespace lamina::registration {

namespace {

std::string fmt(double v) {
  std::ostringstream os;
  os.precision(4);
  os << v;
  return os.str();
}

void check_options(const FiducialDetectionOptions& o) {
  const auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!std::isfinite(o.threshold_hu))
    throw RegistrationError("options", "threshold_hu must be finite");
  if (!positive(o.ball_diameter_mm) || !positive(o.max_volume_mm3) || !positive(o.max_radius_mm) ||
      !positive(o.window_radius_mm)) {
    throw RegistrationError(
        "options",
        "ball_diameter_mm, max_volume_mm3, max_radius_mm and window_radius_mm must be > 0");
  }
  if (!(o.level_fraction >= 0.0 && o.level_fraction < 1.0)) {
    throw RegistrationError("options", "level_fraction must be in [0, 1)");
  }
}

struct IndexBox {
  std::array<std::int64_t, 3> lo{}, hi{};
};

// Voxel index box covering a physical sphere: the direction is orthonormal, so the sphere's
// half-extent along voxel axis a is radius / spacing_a, whatever the obliquity.
IndexBox index_box(const imaging::Volume& v, const Eigen::Vector3d& centre_mm, double radius_mm) {
  const Eigen::Vector3d c = v.physical_to_index(centre_mm);
  IndexBox box;
  for (int a = 0; a < 3; ++a) {
    const double r = radius_mm / v.spacing_mm()[a];
    box.lo[a] = std::max<std::int64_t>(0, static_cast<std::int64_t>(std::floor(c[a] - r)));
    box.hi[a] = std::min<std::int64_t>(static_cast<std::int64_t>(v.dims()[a]) - 1,
                                       static_cast<std::int64_t>(std::ceil(c[a] + r)));
  }
  return box;
}

template <class F>
void for_each_in_sphere(const imaging::Volume& v, const Eigen::Vector3d& centre_mm, double r_in_mm,
                        double r_out_mm, F&& body) {
  const IndexBox box = index_box(v, centre_mm, r_out_mm);
  const double r_in2 = r_in_mm * r_in_mm, r_out2 = r_out_mm * r_out_mm;
  for (std::int64_t k = box.lo[2]; k <= box.hi[2]; ++k)
    for (std::int64_t j = box.lo[1]; j <= box.hi[1]; ++j)
      for (std::int64_t i = box.lo[0]; i <= box.hi[0]; ++i) {
        const Eigen::Vector3d p =
            v.index_to_physical(Eigen::Vector3d(double(i), double(j), double(k)));
        const double d2 = (p - centre_mm).squaredNorm();
        if (d2 < r_in2 || d2 > r_out2) continue;
        body(p, static_cast<double>(v(static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j),
                                      static_cast<std::uint32_t>(k))));
      }
}

// Sub-voxel centroid about `start` (see the header for the weighting).
FiducialCandidate refine_centroid(const imaging::Volume& v, const Eigen::Vector3d& start,
                                  double peak_hu, const FiducialDetectionOptions& o) {
  FiducialCandidate out;
  out.peak_hu = peak_hu;
  Eigen::Vector3d centre = start;
  const double voxel_diag = v.spacing_mm().norm();
  for (int iteration = 0; iteration < 10; ++iteration) {
    std::vector<double> shell;
    for_each_in_sphere(v, centre, o.window_radius_mm,
                       o.window_radius_mm + std::max(1.0, voxel_diag),
                       [&](const Eigen::Vector3d&, double hu) { shell.push_back(hu); });
    double background = -1000.0;  // the shell is empty only at the volume's edge: assume air
    if (!shell.empty()) {
      std::nth_element(shell.begin(), shell.begin() + static_cast<std::ptrdiff_t>(shell.size() / 2),
                       shell.end());
      background = shell[shell.size() / 2];
    }
    const double level = background + o.level_fraction * (peak_hu - background);
    double mass = 0.0;
    Eigen::Vector3d moment = Eigen::Vector3d::Zero();
    for_each_in_sphere(v, centre, 0.0, o.window_radius_mm,
                       [&](const Eigen::Vector3d& p, double hu) {
                         const double w = hu - level;
                         if (w <= 0.0) return;
                         mass += w;
                         moment += w * p;
                       });
    out.background_hu = background;
    if (!(mass > 0.0)) break;
    const Eigen::Vector3d next = moment / mass;
    const double step = (next - centre).norm();
    centre = next;
    if (step < 1e-4) break;
  }
  out.position_image_mm = centre;
  return out;
}

}  // namespace

FiducialDetection detect_fiducials(const imaging::Volume& volume,
                                   const FiducialDetectionOptions& options) {
  check_options(options);
  const auto& dims = volume.dims();
  const std::size_t n = volume.voxel_count();
  const std::int16_t* data = volume.data();
  const double voxel_volume = volume.spacing_mm().prod();
  const double threshold = options.threshold_hu;
  std::vector<std::uint8_t> visited(n, 0);
  FiducialDetection out;
  std::vector<std::size_t> stack;
  std::vector<std::size_t> members;
  const auto nx = static_cast<std::int64_t>(dims[0]), ny = static_cast<std::int64_t>(dims[1]),
             nz = static_cast<std::int64_t>(dims[2]);
  for (std::size_t seed = 0; seed < n; ++seed) {
    if (visited[seed] || data[seed] < threshold) continue;
    // Flood fill, 26-connectivity.
    members.clear();
    stack.assign(1, seed);
    visited[seed] = 1;
    while (!stack.empty()) {
      const std::size_t idx = stack.back();
      stack.pop_back();
      members.push_back(idx);
      const auto i = static_cast<std::int64_t>(idx % dims[0]);
      const auto j = static_cast<std::int64_t>((idx / dims[0]) % dims[1]);
      const auto k = static_cast<std::int64_t>(idx / (static_cast<std::size_t>(dims[0]) * dims[1]));
      for (std::int64_t dk = -1; dk <= 1; ++dk)
        for (std::int64_t dj = -1; dj <= 1; ++dj)
          for (std::int64_t di = -1; di <= 1; ++di) {
            const std::int64_t a = i + di, b = j + dj, c = k + dk;
            if (a < 0 || b < 0 || c < 0 || a >= nx || b >= ny || c >= nz) continue;
            const auto q = static_cast<std::size_t>((c * ny + b) * nx + a);
            if (visited[q] || data[q] < threshold) continue;
            visited[q] = 1;
            stack.push_back(q);
          }
    }
    // Component statistics in physical space.
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    double peak = -std::numeric_limits<double>::infinity();
    std::vector<Eigen::Vector3d> centres;
    centres.reserve(members.size());
    for (std::size_t idx : members) {
      const double i = double(idx % dims[0]), j = double((idx / dims[0]) % dims[1]),
                   k = double(idx / (static_cast<std::size_t>(dims[0]) * dims[1]));
      centres.push_back(volume.index_to_physical(Eigen::Vector3d(i, j, k)));
      sum += centres.back();
      peak = std::max(peak, static_cast<double>(data[idx]));
    }
    const Eigen::Vector3d centroid = sum / static_cast<double>(members.size());
    double radius = 0.0;
    for (const auto& p : centres) radius = std::max(radius, (p - centroid).norm());
    const double component_volume = voxel_volume * static_cast<double>(members.size());
    if (component_volume > options.max_volume_mm3) {
      out.rejected.push_back(
          {centroid, members.size(),
           "too large: " + fmt(component_volume) + " mm^3 > " + fmt(options.max_volume_mm3)});
      continue;
    }
    if (radius > options.max_radius_mm) {
      out.rejected.push_back({centroid, members.size(),
                              "not compact: reaches " + fmt(radius) + " mm from its centroid > " +
                                  fmt(options.max_radius_mm)});
      continue;
    }
    FiducialCandidate candidate = refine_centroid(volume, centroid, peak, options);
    candidate.voxel_count = members.size();
    candidate.volume_mm3 = component_volume;
    out.candidates.push_back(candidate);
    if (out.candidates.size() > options.max_candidates) {
      throw RegistrationError("volume", "more than " + std::to_string(options.max_candidates) +
                                            " bright compact blobs above " + fmt(threshold) +
                                            " HU: not a registration block (threshold too low?)");
    }
  }
  return out;
}

FiducialMatch match_fiducials(const Points& candidates, const Points& model,
                              const FiducialMatchOptions& options) {
  check_point_set(model, "block_model_mm", options.limits);
  for (std::size_t k = 0; k < candidates.size(); ++k) {
    if (!candidates[k].allFinite())
      throw RegistrationError("fiducials", "candidate " + std::to_string(k) + " is not finite");
  }
  if (candidates.size() < model.size()) {
    throw RegistrationError("fiducials",
                            "found " + std::to_string(candidates.size()) +
                                " ball candidates in the volume, the block model has " +
                                std::to_string(model.size()));
  }
  const std::size_t m = model.size();
  std::vector<std::size_t> assignment(m);
  std::vector<bool> used(candidates.size(), false);
  FiducialMatch best;
  double best_rms = std::numeric_limits<double>::infinity();
  double second_rms = std::numeric_limits<double>::infinity();
  std::size_t consistent = 0;
  Points target(m);

  std::function<void(std::size_t)> search = [&](std::size_t k) {
    if (k == m) {
      ++consistent;
      for (std::size_t a = 0; a < m; ++a) target[a] = candidates[assignment[a]];
      const Eigen::Isometry3d T = fit_rigid_unchecked(model, target);
      const double r = rms(residuals_mm(T, model, target));
      if (r < best_rms) {
        second_rms = best_rms;
        best_rms = r;
        best.candidate_of_model = assignment;
      } else if (r < second_rms) {
        second_rms = r;
      }
      return;
    }
    for (std::size_t c = 0; c < candidates.size(); ++c) {
      if (used[c]) continue;
      bool ok = true;
      for (std::size_t j = 0; j < k && ok; ++j) {
        const double d_model = (model[k] - model[j]).norm();
        const double d_image = (candidates[c] - candidates[assignment[j]]).norm();
        ok = std::abs(d_model - d_image) <= options.distance_tolerance_mm;
      }
      if (!ok) continue;
      used[c] = true;
      assignment[k] = c;
      search(k + 1);
      used[c] = false;
    }
  };
  search(0);

  if (consistent == 0) {
    throw RegistrationError(
        "fiducials", "no assignment of the " + std::to_string(candidates.size()) +
                         " candidates to the block model matches its distance pattern within " +
                         fmt(options.distance_tolerance_mm) + " mm");
  }
  if (best_rms > options.max_fit_rms_mm) {
    throw RegistrationError("fiducials", "best match to the block model leaves " + fmt(best_rms) +
                                             " mm RMS (maximum " + fmt(options.max_fit_rms_mm) +
                                             " mm)");
  }
  if (second_rms <= options.max_fit_rms_mm) {
    throw RegistrationError("fiducials", "ambiguous match: two assignments fit the block model (" +
                                             fmt(best_rms) + " and " + fmt(second_rms) +
                                             " mm RMS, both within " + fmt(options.max_fit_rms_mm) +
                                             " mm)");
  }
  best.consistent_assignments = consistent;
  best.second_best_rms_mm = std::isfinite(second_rms) ? second_rms : -1.0;
  best.image_mm.resize(m);
  for (std::size_t a = 0; a < m; ++a) best.image_mm[a] = candidates[best.candidate_of_model[a]];
  best.fit =
      register_paired_points(model, best.image_mm, options.limits, "block_model_mm", "fiducials");
  return best;
}

LocatedFiducials locate_block_fiducials(const imaging::Volume& volume,
                                        const Points& model_markerR_mm,
                                        const FiducialDetectionOptions& detection,
                                        const FiducialMatchOptions& matching) {
  LocatedFiducials out;
  out.detection = detect_fiducials(volume, detection);
  Points candidates;
  for (const auto& c : out.detection.candidates) candidates.push_back(c.position_image_mm);
  out.match = match_fiducials(candidates, model_markerR_mm, matching);
  return out;
}

}  // namespace lamina::registration
