// Basic matrix types of the retrieval library.
#pragma once

#include <Eigen/Core>

namespace colmap_ext {
namespace retrieval {

// One row per vector (a local descriptor, a word, a global descriptor).
using FloatMatrix =
    Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

}  // namespace retrieval
}  // namespace colmap_ext
