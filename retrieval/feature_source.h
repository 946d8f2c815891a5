// Where the retrieval reads local descriptors from; the COLMAP database
// implementation lives in colmap_ext/.
#pragma once

#include "retrieval/types.h"

namespace colmap_ext {
namespace retrieval {

class FeatureSource {
 public:
  virtual ~FeatureSource() = default;

  virtual int NumImages() const = 0;

  // Descriptors (one row each, as floats) of the `max_num_features` features
  // of image `index` (0 <= index < NumImages()) with the largest scale. Called
  // from one thread at a time.
  virtual FloatMatrix ReadTopScaleDescriptors(int index,
                                              int max_num_features) = 0;
};

}  // namespace retrieval
}  // namespace colmap_ext
