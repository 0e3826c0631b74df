// Every combination of requested kernels compiles as GLSL 4.50 (glslangValidator), and only
// what was asked for is in the source.
#include <endocast/kernels/glsl_emitter.hpp>

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>

#include "../test_util.hpp"

using namespace endocast;

namespace {
bool compiles(const std::string& body, const std::filesystem::path& file) {
  std::ofstream(file) << "#version 450\nlayout(local_size_x = 64) in;\n" << body << "void main() {}\n";
  const std::string cmd = "glslangValidator " + file.string() + " > " + file.string() + ".log 2>&1";
  return std::system(cmd.c_str()) == 0;
}
}  // namespace

TEST(GlslEmitter, EveryCombinationCompiles) {
  if (std::system("glslangValidator --version > /dev/null 2>&1") != 0) GTEST_SKIP() << "glslangValidator missing";
  const auto dir = endocast::test::temp_dir();
  int n = 0;
  for (unsigned mask = 0; mask < 128; ++mask)
    for (GlslField field : {GlslField::Trilinear, GlslField::CubicBSpline, GlslField::CubicBSplineTaps}) {
      if (!(mask & 32) && field != GlslField::CubicBSpline) continue;  // the field matters only for hit search
      GlslRequest r;
      r.bspline_taps = mask & 1;
      r.gpu_value = mask & 2;
      r.gpu_gradient = mask & 4;
      r.gpu_hessian = mask & 8;
      r.curvature = mask & 16;
      r.hit_search = mask & 32;
      r.transition_classifier = mask & 64;
      r.field = field;
      const auto file = dir / ("k" + std::to_string(n++) + ".comp");
      EXPECT_TRUE(compiles(emit_glsl(r), file)) << file << "\n" << endocast::test::read_file(file.string() + ".log");
    }
}

TEST(GlslEmitter, OnlyWhatIsAskedForIsEmitted) {
  GlslRequest r;
  r.gpu_value = true;
  const std::string value = emit_glsl(r);
  EXPECT_NE(value.find("float endocast_gpu_value(vec3 p)"), std::string::npos);
  for (const char* absent : {"endocast_gpu_hessian", "endocast_gpu_gradient", "endocast_curvature",
                             "endocast_transition_probability", "endocast_find_crossing", "endocast_fetch_texel",
                             "endocast_bspline_d2w(", "ENDOCAST_", "real"})
    EXPECT_EQ(value.find(absent), std::string::npos) << absent;
  r = GlslRequest{};
  r.curvature = true;
  r.texture_layer = true;
  const std::string curv = emit_glsl(r);
  EXPECT_EQ(curv.find("sampler3D"), std::string::npos);  // curvature needs no texture
  EXPECT_NE(curv.find("const float endocast_pi"), std::string::npos);
  // constants are written once
  r.transition_classifier = r.hit_search = r.gpu_hessian = r.gpu_gradient = r.bspline_taps = true;
  const std::string all = emit_glsl(r);
  EXPECT_EQ(all.find("endocast_pi ="), all.rfind("endocast_pi ="));
  EXPECT_EQ(all.find("vec4 endocast_bspline_w("), all.rfind("vec4 endocast_bspline_w("));
}
