// libFuzzer target: the CSV reader (peic::gp::read_csv_header / read_csv_columns).
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "fuzz_util.hpp"
#include "peic/core/error.hpp"
#include "peic/gp/csv.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const peic::fuzz::ScratchFile file(".csv");
  const std::string& path = file.write(data, size);
  try {
    const std::vector<std::string> header = peic::gp::read_csv_header(path);
    // All columns, then a reordered selection with a repeat and a missing one.
    (void)peic::gp::read_csv_columns(path, header);
    std::vector<std::string> some{header.back(), header.front()};
    (void)peic::gp::read_csv_columns(path, some);
    some.push_back("no_such_column");
    (void)peic::gp::read_csv_columns(path, some);
  } catch (const peic::Error&) {
  }
  return 0;
}
