// Private to src/nn: includes Eigen under its own namespace name. The nn kernels are compiled
// with target-specific flags on the host (see firmware_core/CMakeLists.txt, SLOWFEAT_NN_ARCH);
// renaming the namespace keeps their Eigen instantiations distinct symbols from the ones in
// the rest of the program (built for baseline x86-64), so the linker can never mix an
// AVX-512 copy of a template into baseline code or the other way round (an ODR violation).
#pragma once

#define Eigen sf_nn_Eigen
#include <Eigen/Core>
