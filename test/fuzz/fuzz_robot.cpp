// libFuzzer target: the robot file loader (peic::load_robot_file). A file that
// loads has a consistent description: joints, drives, limits and encoders agree.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "fuzz_util.hpp"
#include "peic/core/error.hpp"
#include "peic/core/robot.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const peic::fuzz::ScratchFile file(".yaml");
  const std::string& path = file.write(data, size);
  try {
    const peic::RobotDescription d = peic::load_robot_file(path);
    const std::size_t N = d.joints.size();
    if (d.num_actuated < 1 || d.num_actuated >= static_cast<int>(N) || d.input_limits.size() != std::size_t(d.num_actuated) ||
        d.encoder_resolution.size() != N || d.prismatic.size() != N || d.joint_from_model.rows() != long(N) ||
        d.model_from_joint.rows() != long(N))
      std::abort();  // a description that loaded but does not hold together
  } catch (const peic::Error&) {
  }
  return 0;
}
