// peic_bench main: Google Benchmark's, plus one extra command for bench/loop:
//   peic_bench --peic_save_models=DIR
// writes the control-step GP models (control_fixture.hpp) as DIR/<case>.gpm
// (furuta_eic_gp.gpm, leg_peic_gp.gpm) and exits, so the LCM loop runs the same
// controllers as BM_ControlStep.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <string>

#ifndef PEIC_BENCH_NO_CONTROL
#include "control_fixture.hpp"
#include "peic/gp/model_file.hpp"
#endif

int main(int argc, char** argv) {
#ifndef PEIC_BENCH_NO_CONTROL
  constexpr const char* kSave = "--peic_save_models=";
  for (int i = 1; i < argc; ++i) {
    if (std::strncmp(argv[i], kSave, std::strlen(kSave)) != 0) continue;
    const std::string dir = argv[i] + std::strlen(kSave);
    try {
      std::filesystem::create_directories(dir);
      for (const std::string& name : peic::bench::control_cases()) {
        peic::bench::ControlFixture& f = peic::bench::control_fixture(name);
        if (!f.stack.gp) continue;
        const std::string path = dir + "/" + name + ".gpm";
        peic::gp::save_model(*f.stack.gp, path);
        std::printf("%s\n", path.c_str());
      }
    } catch (const std::exception& e) {
      std::fprintf(stderr, "peic_bench: %s\n", e.what());
      return 1;
    }
    return 0;
  }
#endif
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
