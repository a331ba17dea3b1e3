#include "bench_scene.hpp"

#include <chrono>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "process.hpp"

using namespace std::chrono_literals;

namespace lamina::testing {

namespace {

void run_or_throw(const std::vector<std::string>& argv, const std::string& log,
                  std::chrono::milliseconds timeout) {
  ChildProcess p(argv, log);
  if (p.wait(timeout) != 0) throw std::runtime_error(argv[1] + " failed:\n" + p.log());
}

std::string number(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

}  // namespace

BenchScene make_bench_scene(const std::string& dir, const BenchSceneOptions& options) {
  run_or_throw({LAMINA_EXE, "phantom", "--out", dir + "/ph"}, dir + "/phantom.log", 120s);
  std::vector<std::string> scene = {"/usr/bin/python3",
                                    std::string(LAMINA_SOURCE_DIR) + "/scripts/lib/bench_scene.py",
                                    dir + "/ph/ground_truth.json",
                                    dir + "/ph/box.json",
                                    "--out-dir",
                                    dir};
  if (options.tracker_noise_mm)
    scene.insert(scene.end(), {"--noise-mm", number(*options.tracker_noise_mm)});
  run_or_throw(scene, dir + "/scene.log", 30s);

  BenchScene s;
  s.dir = dir;
  s.volume = dir + "/ph/phantom.nrrd";
  s.ndi_scene = dir + "/ndi_scene.json";
  auto box = nlohmann::json::parse(read_file(dir + "/ph/box.json"));
  auto& b = box["bounds_mm"];
  for (const auto& [axis, half_mm] :
       {std::pair{0, options.box_half_x_mm}, std::pair{1, options.box_half_y_mm}}) {
    if (!half_mm) continue;
    const double centre_mm = (b[2 * axis].get<double>() + b[2 * axis + 1].get<double>()) / 2;
    b[2 * axis] = centre_mm - *half_mm;
    b[2 * axis + 1] = centre_mm + *half_mm;
  }
  s.box = dir + "/box_ground.json";
  std::ofstream(s.box) << box.dump(1);
  const auto bench = nlohmann::json::parse(read_file(dir + "/bench.json"));
  s.world = dir + "/world.json";
  s.truth = dir + "/bench.json";
  const auto& c = bench.at("box_centre_robot_mm");
  s.box_centre_robot_mm =
      Eigen::Vector3d(c[0].get<double>(), c[1].get<double>(), c[2].get<double>());
  return s;
}

}  // namespace lamina::testing
