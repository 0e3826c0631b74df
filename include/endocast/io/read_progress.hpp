#pragma once
/// @file io/read_progress.hpp
/// @brief Progress of the volume readers, for a progress bar: while a `ReadProgress` lives, the
/// reads of voxel data on the same thread call it with the fraction done.

#include <cstdint>
#include <functional>
#include <utility>

namespace endocast {

namespace detail {
struct ReadProgressState {
  std::function<void(double)> report;
  std::uint64_t done = 0, total = 0;
};
inline thread_local ReadProgressState* read_progress_state = nullptr;

/// Sets the bytes the next volume will move (voxel bytes read, compressed bytes read and
/// decompressed) and reports 0.
inline void begin_read_progress(std::uint64_t total) {
  if (!read_progress_state) return;
  read_progress_state->done = 0;
  read_progress_state->total = total;
  read_progress_state->report(0.0);
}
inline void advance_read_progress(std::uint64_t bytes) {
  ReadProgressState* s = read_progress_state;
  if (!s || s->total == 0) return;
  s->done = s->done + bytes < s->total ? s->done + bytes : s->total;
  s->report(double(s->done) / double(s->total));
}
inline void end_read_progress() {
  if (read_progress_state && read_progress_state->total > 0) read_progress_state->report(1.0);
}
}  // namespace detail

/// Reports the progress of `read_volume`, `read_nrrd`, `read_metaimage` and `read_raw` on this
/// thread while it lives: `report(fraction)` with the fraction (0 to 1, never decreasing within
/// one volume) of the voxel data read and decompressed, at least every 8 MiB, 0 at the start of
/// the data and 1 at its end. Headers are not counted (they are small). Not copyable; nests by
/// replacing the outer one until it ends. `report` must not throw.
class ReadProgress {
public:
  explicit ReadProgress(std::function<void(double)> report)
      : state_{std::move(report), 0, 0}, outer_(detail::read_progress_state) {
    detail::read_progress_state = &state_;
  }
  ~ReadProgress() { detail::read_progress_state = outer_; }
  ReadProgress(const ReadProgress&) = delete;
  ReadProgress& operator=(const ReadProgress&) = delete;

private:
  detail::ReadProgressState state_;
  detail::ReadProgressState* outer_;
};

}  // namespace endocast
