// endocast report cleanse: the cleansed CT volume (cleanse/cleansed_volume.hpp) against the
// phantom's truth (phantom/cleansed_volume_error.hpp), on every preset, with its time.

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <initializer_list>
#include <utility>
#include <string>
#include <vector>

#include <endocast/analysis/centreline.hpp>
#include <endocast/cleanse/cleansed_volume.hpp>
#include <endocast/detail/json_writer.hpp>
#include <endocast/detail/parallel.hpp>
#include <endocast/phantom/cleansed_volume_error.hpp>
#include <endocast/phantom/phantom.hpp>

#include "report.hpp"

namespace endocast::cli {

namespace {
// the goals of issue 29, in mm and voxels
constexpr double goal_median_mm = 0.3, goal_p95_mm = 1.5, goal_seconds = 30.0;

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// "key": value for each pair, into the object being written
void numbers(detail::JsonWriter& j, std::initializer_list<std::pair<const char*, double>> fields) {
  for (const auto& [key, value] : fields) {
    j.key(key);
    j.number(value);
  }
}

void distances_json(detail::JsonWriter& j, const char* key, const CleansedVolumeError::Distances& d) {
  j.key(key);
  j.object_begin();
  numbers(j, {{"count", double(d.count)}, {"median_mm", d.median}, {"p95_mm", d.p95}, {"mean_signed_mm", d.mean_signed}});
  j.object_end();
}
}  // namespace

int report_volume_cleansing(const std::filesystem::path& out_dir, unsigned threads, const std::vector<std::string>& presets) {
  std::filesystem::create_directories(out_dir);
  ReportPage page("The cleansed volume: measured on the phantom", "endocast report cleanse", threads);
  detail::JsonWriter& j = page.json;
  j.key("presets");
  j.array_begin();
  std::string& md = page.markdown;
  md += "Each preset's volume is cleansed as `endocast "
      "cleanse` does it (the lumen from the centreline found in the volume, the derived thresholds) and compared with "
      "the phantom's truth (phantom/cleansed_volume_error.hpp): the -500 HU surface of the cleansed volume, at its "
      "crossings between neighbouring voxels within 5 mm of true tagged material, against the true mucosa (|distance| "
      "median and 95th percentile, and the signed mean, positive into the wall); tagged voxels left (brighter than "
      "+200 HU after cleansing, their centre in the true lumen at least a voxel from the mucosa, not in fluid that the "
      "phantom's spread of the fluid's HU leaves at +200 HU or below there: that fluid is not tagged); changed voxels, and "
      "those farther than 3 mm from the true fluid and stool. Times: the centreline and the cleansing, without the "
      "phantom's generation and the file writing.\n\n"
      "| preset | size | under fluid median / p95 / signed (mm) | wall in air near it median / p95 (mm) | under stool "
      "median / p95 (mm) | tagged voxels left | changed voxels | changed > 3 mm (max mm) | centreline (s) | cleansing (s) "
      "| goals |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (const std::string& name : presets) {
    const Phantom ph(phantom_preset(name));
    const Volume<std::uint16_t> ct = ph.generate(threads);
    auto t0 = std::chrono::steady_clock::now();
    CentrelineParams cp;
    cp.threads = threads;
    const Centreline line = find_centreline(ct, cp);
    const double centreline_s = seconds_since(t0);
    CleanseParams q;
    q.gravity = ph.gravity();
    q.threads = threads;
    q.extra_seeds = line.points();
    t0 = std::chrono::steady_clock::now();
    const CleansedVolume<std::uint16_t> c = cleanse_volume(ct, q);
    const double cleanse_s = seconds_since(t0);
    CleansedVolumeErrorParams ep;
    ep.threads = threads;
    const CleansedVolumeError e = measure_cleansed_volume(ph, ct, c, ep);
    const bool met = e.under_fluid.median <= goal_median_mm && e.under_fluid.p95 <= goal_p95_mm && e.tagged_left == 0 &&
                     e.changed_far == 0 && centreline_s + cleanse_s < goal_seconds;
    const glm::u64vec3 sz = ct.size();
    char row[900];
    std::snprintf(row, sizeof row,
                  "| %s | %llu x %llu x %llu | %.3f / %.3f / %+.3f | %.3f / %.3f | %.3f / %.3f | %llu | %llu | %llu (%.2f) | %.2f | "
                  "%.2f | %s |\n",
                  name.c_str(), static_cast<unsigned long long>(sz.x), static_cast<unsigned long long>(sz.y),
                  static_cast<unsigned long long>(sz.z), e.under_fluid.median, e.under_fluid.p95, e.under_fluid.mean_signed,
                  e.air_near_tagged.median, e.air_near_tagged.p95, e.under_stool.median, e.under_stool.p95,
                  static_cast<unsigned long long>(e.tagged_left), static_cast<unsigned long long>(e.changed),
                  static_cast<unsigned long long>(e.changed_far), e.changed_max_mm, centreline_s, cleanse_s, met ? "met" : "not met");
    md += row;
    std::printf("%s", row);
    std::fflush(stdout);
    j.object_begin();
    j.field("preset", name);
    j.key("size");
    j.array_begin();
    for (int a = 0; a < 3; ++a) j.number(double(sz[a]));
    j.array_end();
    distances_json(j, "under_fluid", e.under_fluid);
    distances_json(j, "air_near_tagged", e.air_near_tagged);
    distances_json(j, "under_stool", e.under_stool);
    numbers(j, {{"tagged_left", double(e.tagged_left)},
                {"changed", double(e.changed)},
                {"changed_far", double(e.changed_far)},
                {"changed_max_mm", e.changed_max_mm},
                {"tagged_voxels", double(c.tagged)},
                {"layer_voxels", double(c.layer)},
                {"wall_voxels", double(c.wall)},
                {"band_mm", c.band_mm},
                {"film_hu", c.film_hu},
                {"centreline_seconds", centreline_s},
                {"cleanse_seconds", cleanse_s}});
    j.field("goals_met", met);
    j.object_end();
  }
  j.array_end();
  j.object_end();
  md += "\nGoals (issue 29): under fluid median <= 0.3 mm and 95th percentile <= 1.5 mm, no tagged voxel left, nothing "
        "changed farther than 3 mm from the fluid, centreline and cleansing together under 30 s (the whole colon is "
        "512 x 512 x 480, more than the 512 x 512 x 400 of the goal).\n";
  write_text(out_dir / "volume-cleansing-report.json", j.str() + "\n");
  write_text(out_dir / "volume-cleansing-report.md", md);
  std::printf("wrote %s and %s\n", (out_dir / "volume-cleansing-report.md").string().c_str(),
              (out_dir / "volume-cleansing-report.json").string().c_str());
  return 0;
}

}  // namespace endocast::cli
