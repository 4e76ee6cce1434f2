// Uses every installed library through its umbrella header: the planner interpolates a
// two-joint task read from text (so yaml-cpp, a private dependency of the static
// planner, must link), export turns it into a verified float blob in memory in one call,
// and the firmware's blob parser rejects bytes that are not a blob.
#include <cstddef>
#include <cstdio>

#include <mqrbf/export.hpp>
#include <mqrbf/firmware.hpp>
#include <mqrbf/planner.hpp>

int main() {
  namespace planner = mqrbf::planner;
  const planner::Result<planner::Task> task = planner::parse_task(
      "units: deg\n"
      "joints: [a, b]\n"
      "waypoints: [[0, 0], [30, 60], [55, 35]]\n"
      "intervals: [2, 2]\n"
      "sigma: 1\n"
      "limits: {velocity: [500, 500], acceleration: [2000, 2000], jerk: [10000, 10000]}\n",
      "consumer.yaml");
  if (!task) {
    std::printf("task: %s\n", task.error().message.c_str());
    return 1;
  }
  const planner::Result<planner::Trajectory> trajectory = planner::interpolate(*task);
  if (!trajectory) {
    std::printf("interpolate: %s\n", trajectory.error().message.c_str());
    return 1;
  }
  const planner::Result<planner::Samples> samples = planner::sample(*trajectory, 100.0);
  if (!samples) return 1;
  const double t = trajectory->duration();
  std::printf("samples: %d\nq(T) = %.6g %.6g\n", samples->count(), trajectory->derivative(0, 0, t),
              trajectory->derivative(1, 0, t));

  const planner::Result<planner::VerifiedBlob> blob =
      planner::verified_blob(*trajectory, planner::expectations_of(*task), {mqrbf::ScalarFormat::f32, 0});
  if (!blob) {
    std::printf("verified_blob: %s\n", blob.error().message.c_str());
    return 1;
  }
  std::printf("verified blob: %zu bytes, %s\n", blob->bytes.size(),
              blob->safety.safe() ? "safe to run" : blob->safety.first_failure().c_str());

  alignas(8) const std::byte not_a_blob[64] = {};
  mqrbf::BlobView view;
  std::printf("blob check: %s\n", mqrbf::to_string(mqrbf::parse_blob(not_a_blob, view).code()));
  return 0;
}
