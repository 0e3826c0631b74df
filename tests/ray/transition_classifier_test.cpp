// Synthetic intensity profiles across a surface hit: the classifier's p for the four cases of
// the paper (air -> tissue, air -> fluid, thin tissue over fluid, fluid level touching a fold).
#include <endocast/ray/transition_classifier.hpp>

#include <gtest/gtest.h>

#include <cmath>

using namespace endocast;
using dvec3 = glm::dvec3;

namespace {
// a 1D profile along depth d (mm) behind the surface point, blurred with sigma 0.5 mm
double edge(double d, double at, double from, double to) {
  return from + (to - from) * 0.5 * (1 + std::erf((d - at) / (0.5 * std::sqrt(2.0))));
}
const dvec3 hit{0, 0, 0};
const dvec3 up{0, 1, 0};
}  // namespace

TEST(TransitionClassifier, AirToTissueIsNotFluid) {
  // the wall: air, 3 mm of tissue, fat; seen from above
  auto f = [](dvec3 p) { const double d = -p.y; return edge(d, 0, -1000, 40) + edge(d, 3, 0, -140); };
  const double p = classify_transition(f, hit, up, 700.0, up, TransitionParams::paper());
  EXPECT_LT(p, 0.02);
}

TEST(TransitionClassifier, AirToFluidLevelIsFluid) {
  auto f = [](dvec3 p) { return edge(-p.y, 0.3, -1000, 800); };
  EXPECT_GT(classify_transition(f, hit, up, 1300.0, up, TransitionParams::paper()), 0.98);
  // tagged stool (+600 HU) counts as tagged material too
  auto stool = [](dvec3 p) { return edge(-p.y, 0.3, -1000, 600); };
  EXPECT_GT(classify_transition(stool, hit, up, 1100.0, up, TransitionParams::paper()), 0.9);
}

TEST(TransitionClassifier, ThinTissueOverFluidIsDoubtful) {
  // a fold's flank in air: 1.5 mm of tissue, then fluid behind it, the normal sideways
  const dvec3 side{1, 0, 0};
  auto f = [](dvec3 p) { const double d = -p.x; return edge(d, 0, -1000, 40) + edge(d, 1.5, 0, 760); };
  const double p = classify_transition(f, hit, side, 700.0, up, TransitionParams::paper());
  EXPECT_GT(p, 0.0);   // fluid lies behind it: the partial-volume pass will look
  EXPECT_LT(p, 0.5);   // but the soft edge and the sideways normal keep p low
}

TEST(TransitionClassifier, FluidLevelTouchingAFoldStaysLikely) {
  // the level meets a fold: the normal tilts by 40 degrees and the edge softens a little
  const dvec3 tilted = glm::normalize(dvec3(std::sin(0.7), std::cos(0.7), 0));
  auto f = [](dvec3 p) { return edge(-p.y, 0.3, -1000, 800); };
  const double p = classify_transition(f, hit, tilted, 1000.0, up, TransitionParams::paper());
  EXPECT_GT(p, 0.5);
  EXPECT_LT(p, 1.0);
}

TEST(TransitionClassifier, PureFunctionOfItsCuesWithNanAsNoEvidence) {
  const TransitionParams q = TransitionParams::paper();
  EXPECT_EQ(transition_probability(100.0, 2000.0, 1.0, q), 0.0);
  EXPECT_EQ(transition_probability(900.0, 2000.0, 1.0, q), 1.0);
  EXPECT_DOUBLE_EQ(transition_probability(350.0, 2000.0, 1.0, q), 0.5);
  EXPECT_DOUBLE_EQ(transition_probability(900.0, 0.0, -1.0, q), 0.25);
  EXPECT_EQ(transition_probability(std::nan(""), 2000.0, 1.0, q), 0.0);
  EXPECT_DOUBLE_EQ(transition_probability(900.0, std::nan(""), 1.0, q), 0.5);
  for (double m = -2000; m < 3000; m += 137)
    for (double g = -10; g < 3000; g += 311)
      for (double a = -1; a <= 1; a += 0.25) {
        const double p = transition_probability(m, g, a, q);
        EXPECT_GE(p, 0.0);
        EXPECT_LE(p, 1.0);
      }
  TransitionParams step = q;
  step.mip_hi_hu = step.mip_lo_hu;  // degenerate edges: a step
  EXPECT_EQ(transition_probability(step.mip_lo_hu, 2000.0, 1.0, step), 1.0);
  EXPECT_EQ(transition_probability(step.mip_lo_hu - 1, 2000.0, 1.0, step), 0.0);
}
