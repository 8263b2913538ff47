// The list of self-test suites. Each module of firmware_core adds its suite here; the
// controller image and the host test both call run_all_suites().
#pragma once

#include "check.h"

namespace sf {
namespace selftest {

void run_core_checks(Checker& c);
void run_features_checks(Checker& c);
void run_nn_checks(Checker& c);
void run_quant_checks(Checker& c);

inline void run_all_suites(Checker& c) {
  run_core_checks(c);
  run_features_checks(c);
  run_nn_checks(c);
  run_quant_checks(c);
}

}  // namespace selftest
}  // namespace sf
