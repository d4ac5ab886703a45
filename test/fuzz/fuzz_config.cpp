// libFuzzer target: the experiment config loader (peic::load_experiment_config).
// A config that loads must also give a controller configuration.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_util.hpp"
#include "peic/experiment/config.hpp"
#include "peic/core/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const peic::fuzz::ScratchFile file(".yaml");
  const std::string& path = file.write(data, size);
  try {
    const peic::ExperimentConfig c = peic::load_experiment_config(path);
    (void)c.controller.controller_config();
  } catch (const peic::Error&) {
  }
  return 0;
}
