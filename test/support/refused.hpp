// An options struct's validate() refuses a bad value with the field named.
#pragma once

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

namespace peic::test {

/// Expects options.validate() to throw std::invalid_argument whose message names `field`.
template <class Options>
void expect_refused(const Options& options, const char* field) {
  try {
    options.validate();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    return;
  }
  ADD_FAILURE() << field << " accepted";
}

}  // namespace peic::test
