// libFuzzer target: the MuJoCo model loading wrapper (peic::sim::load_mjcf, MJCF
// or URDF through MuJoCo's parser). A model that loads must give an mjData.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_util.hpp"
#include "peic/core/error.hpp"
#include "peic/sim/mjcf_model.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const peic::fuzz::ScratchFile file(".xml");
  const std::string& path = file.write(data, size);
  try {
    const peic::sim::MjModelPtr m = peic::sim::load_mjcf(path);
    (void)peic::sim::make_data(*m);
  } catch (const peic::Error&) {
  }
  return 0;
}
