#pragma once
// The small phantom most tests render, extract and measure: the default (paper) phantom at
// 96 x 96 x 128 voxels of 1.5 mm, generated in well under a second.

#include <endocast/phantom/phantom.hpp>

namespace endocast::test {

inline PhantomParams small_phantom_params() {
  PhantomParams p;
  p.size = {96, 96, 128};
  p.spacing = {1.5, 1.5, 1.5};
  return p;
}

}  // namespace endocast::test
