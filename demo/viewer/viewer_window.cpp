#include "viewer_window.hpp"
#include "messages.hpp"

#include <endocast/io/detail/file_io.hpp>
#include <endocast/render/camera_file.hpp>

#include <glad/gl.h>

#include <algorithm>
#include <string>
#include <utility>

#include <GLFW/glfw3.h>
#include <imgui.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <future>
#include <thread>

#include <endocast/error.hpp>
#include <endocast/io/png.hpp>
#include <endocast/io/read_progress.hpp>

namespace endocast::viewer {

namespace {

double seconds_now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

// what the ray program depends on: when none of it changes, the G-buffers are reused
std::vector<double> ray_key(const Camera& c, const Settings& s) {
  return {c.eye.x, c.eye.y, c.eye.z, c.direction.x, c.direction.y, c.direction.z, c.up.x, c.up.y, c.up.z,
          double(c.model), c.fov_degrees, double(s.cleansing), s.iso_hu, s.second_iso_hu, s.step_voxels,
          double(s.refine_steps), double(s.mip_samples), double(s.k), double(s.subsamples), s.gravity_x, s.gravity_y,
          s.gravity_z, s.render_scale};
}

struct Keys {
  GLFWwindow* window;
  bool previous[GLFW_KEY_LAST + 1] = {};
  bool pressed(int key) {  // went down since the last frame
    const bool down = glfwGetKey(window, key) == GLFW_PRESS;
    const bool edge = down && !previous[key];
    previous[key] = down;
    return edge;
  }
  [[nodiscard]] bool down(int key) const { return glfwGetKey(window, key) == GLFW_PRESS; }
};

double scroll_accumulated = 0;
void on_scroll(GLFWwindow*, double, double dy) { scroll_accumulated += dy; }
// GLFW's own words, kept to follow the viewer's message as the detail (a bare "GLFW error 65544"
// first says nothing to a reader)
std::string glfw_errors;
void on_glfw_error(int code, const char* text) {
  if (glfw_errors.size() < 2000) glfw_errors += std::string(glfw_errors.empty() ? "" : "; ") + text + " (GLFW error " + std::to_string(code) + ")";
}
std::string glfw_detail() { return glfw_errors.empty() ? std::string() : "GLFW said: " + std::exchange(glfw_errors, {}) + "\n"; }
void on_glfw_error_in_window(int code, const char* text) { cli::print_message("endocast-viewer: GLFW error %d: %s\n", code, text); }

void tooltip(const char* text) {
  if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s", text);
}

// one widget per entry of the settings table, grouped as the table is
void settings_widgets(Settings& s) {
  // the sliders leave room for the longest name beside them (the panel's width would cut it)
  float longest = 0;
  for (const SettingInfo& info : setting_table()) longest = std::max(longest, ImGui::CalcTextSize(info.name).x);
  ImGui::PushItemWidth(-(longest + ImGui::GetStyle().ItemInnerSpacing.x * 2));
  const char* open_group = nullptr;
  bool open = false;
  for (const SettingInfo& info : setting_table()) {
    if (std::string(info.group) == "View") continue;
    if (!open_group || std::string(open_group) != info.group) {
      open_group = info.group;
      open = ImGui::CollapsingHeader(info.group, std::string(info.group) == "Camera" ? ImGuiTreeNodeFlags_DefaultOpen : 0);
    }
    if (!open) continue;
    if (auto* b = std::get_if<bool Settings::*>(&info.member)) ImGui::Checkbox(info.name, &(s.*(*b)));
    else if (auto* i = std::get_if<int Settings::*>(&info.member)) ImGui::SliderInt(info.name, &(s.*(*i)), int(info.lo), int(info.hi));
    else ImGui::SliderFloat(info.name, &(s.*std::get<float Settings::*>(info.member)), float(info.lo), float(info.hi));
    tooltip(info.help);
  }
  ImGui::PopItemWidth();
}

}  // namespace

int run_window(const Options& o, const Settings& initial, const std::vector<std::string>& warnings,
               const std::function<cli::Input()>& load) {
  glfwSetErrorCallback(on_glfw_error);
  if (!glfwInit()) {
    cli::print_message("endocast-viewer: no display (DISPLAY is not set or the X server cannot be reached).\n"
                       "Run it on a desktop, under xvfb-run, or without a window: --headless --screenshot FILE.png\n%s",
                       glfw_detail().c_str());
    return 1;
  }
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 4);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 5);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
  GLFWwindow* window = glfwCreateWindow(int(o.width), int(o.height), "endocast viewer", nullptr, nullptr);
  if (!window) {
    glfwTerminate();
    cli::print_message("endocast-viewer: cannot open an OpenGL 4.5 core window (driver too old?); try --headless\n%s",
                       glfw_detail().c_str());
    return 1;
  }
  glfwMakeContextCurrent(window);
  glfwSwapInterval(1);
  if (!gladLoadGL(reinterpret_cast<GLADloadfunc>(glfwGetProcAddress))) {
    glfwDestroyWindow(window);
    glfwTerminate();
    cli::print_message("endocast-viewer: cannot load the OpenGL functions\n%s", glfw_detail().c_str());
    return 1;
  }
  if (const std::string said = glfw_detail(); !said.empty()) cli::print_message("endocast-viewer: %s", said.c_str());
  glfwSetErrorCallback(on_glfw_error_in_window);  // from here on there is no message of our own to follow
  glfwSetScrollCallback(window, on_scroll);  // before ImGui, which chains to it
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGui::GetIO().IniFilename = nullptr;  // the viewer keeps its own settings file
  ImGui::StyleColorsDark();
  ImGui_ImplGlfw_InitForOpenGL(window, true);
  ImGui_ImplOpenGL3_Init("#version 450");

  int status = 0;
  const bool scripted = !o.screenshot.empty();
  const std::filesystem::path settings_path = o.settings_file.empty() ? default_settings_path() : o.settings_file;
  std::unique_ptr<Scene> scene;
  std::string problem;  // a failure to show (and, scripted, to exit with)
  try {
    // load on a thread, keep the window alive with a progress bar meanwhile
    std::atomic<double> read_fraction{-1.0};  // the readers' progress, from the loading thread
    auto loading = std::async(std::launch::async, [&] {
      const ReadProgress progress([&](double f) { read_fraction.store(f); });
      return load();
    });
    const double t0 = seconds_now();
    while (loading.wait_for(std::chrono::milliseconds(30)) != std::future_status::ready) {
      glfwPollEvents();
      ImGui_ImplOpenGL3_NewFrame();
      ImGui_ImplGlfw_NewFrame();
      ImGui::NewFrame();
      ImGui::SetNextWindowPos(ImVec2(20, 20));
      ImGui::Begin("Loading", nullptr, ImGuiWindowFlags_AlwaysAutoResize);
      const double elapsed = seconds_now() - t0;
      const double f = read_fraction.load();
      const std::string what = o.input_args.empty() || o.input_args.front() == "--phantom" ? "generating the phantom" : "reading " + o.input_args.front();
      ImGui::Text("%s ... %.1f s", what.c_str(), elapsed);
      if (f >= 0) ImGui::ProgressBar(float(f), ImVec2(320, 0), "voxels read");  // files report their progress; the phantom does not
      ImGui::End();
      ImGui::Render();
      int fw = 0, fh = 0;
      glfwGetFramebufferSize(window, &fw, &fh);
      glViewport(0, 0, fw, fh);
      glClearColor(0.05f, 0.05f, 0.06f, 1);
      glClear(GL_COLOR_BUFFER_BIT);
      ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
      glfwSwapBuffers(window);
    }
    scene = std::make_unique<Scene>(loading.get(), initial, o.start);
    if (o.fly) scene->start_flight();
    std::string why;
    if (o.coverage && !scene->track_seen(why)) cli::print_message("endocast-viewer: cannot track what is seen: %s\n", why.c_str());
    if (o.polyps) {
      if (!o.findings.empty()) scene->set_findings_path(o.findings);
      if (scene->find_polyps(why)) print_polyp_candidates(*scene);
      else cli::print_message("endocast-viewer: cannot find polyp candidates: %s\n", why.c_str());
    }
  } catch (const std::exception& e) {
    problem = e.what();
  }

  Keys keys{window};
  bool flying = o.fly;
  int frames_done = 0;
  double last = seconds_now(), frame_ms = 0;
  std::vector<double> last_key;
  std::string message = warnings.empty() ? "" : std::to_string(warnings.size()) + " settings warning(s), see the terminal";
  double message_until = seconds_now() + 8;
  std::string cleansed_said;
  double mouse_x = 0, mouse_y = 0;
  glfwGetCursorPos(window, &mouse_x, &mouse_y);
  int shots = 0;
  std::string eye_problem_said;
  bool want_shot = false, want_visit = false, want_polyps = false;
  int polyp_visit = -1;  // the candidate to fly to next (-1: none asked)
  std::size_t polyp_at = 0;  // key C: the candidate after the last one visited
  double tint_refreshed = 0;
  bool tint_stale = false;
  while (!glfwWindowShouldClose(window)) {
    glfwPollEvents();
    const double now = seconds_now();
    const double dt = scripted ? 1.0 / 30 : std::min(now - last, 0.25);
    frame_ms = (now - last) * 1000;
    last = now;
    if (!problem.empty() && scripted) break;
    ImGui_ImplOpenGL3_NewFrame();
    ImGui_ImplGlfw_NewFrame();
    ImGui::NewFrame();
    int fw = 0, fh = 0;
    glfwGetFramebufferSize(window, &fw, &fh);
    if (scene) {
      Settings& s = scene->settings;
      const ImGuiIO& io = ImGui::GetIO();
      double mx = 0, my = 0;
      glfwGetCursorPos(window, &mx, &my);
      if (!io.WantCaptureMouse && glfwGetMouseButton(window, GLFW_MOUSE_BUTTON_RIGHT) == GLFW_PRESS)
        scene->camera.turn((mx - mouse_x) * s.mouse_degrees_per_px, -(my - mouse_y) * s.mouse_degrees_per_px);
      mouse_x = mx, mouse_y = my;
      if (!io.WantCaptureMouse && scroll_accumulated != 0)
        s.move_speed_mm_s = float(std::clamp(s.move_speed_mm_s * std::pow(1.2, scroll_accumulated), 0.5, 200.0));
      scroll_accumulated = 0;
      if (!io.WantCaptureKeyboard) {
        glm::dvec3 delta(0.0);
        const FlyCamera& c = scene->camera;
        if (keys.down(GLFW_KEY_W)) delta += c.forward();
        if (keys.down(GLFW_KEY_S)) delta -= c.forward();
        if (keys.down(GLFW_KEY_D)) delta += c.right();
        if (keys.down(GLFW_KEY_A)) delta -= c.right();
        if (keys.down(GLFW_KEY_R)) delta += c.up();
        if (keys.down(GLFW_KEY_F)) delta -= c.up();
        if (glm::length(delta) > 0) scene->move(glm::normalize(delta) * (s.move_speed_mm_s * dt)), flying = false;
        if (keys.pressed(GLFW_KEY_SPACE) && scene->has_centreline()) {
          flying = !flying;
          if (flying) scene->start_flight();
        }
        if (keys.pressed(GLFW_KEY_B) && scene->has_centreline()) scene->reverse_flight();
        if (keys.pressed(GLFW_KEY_N) && scene->pose_count() > 0) scene->reset_to_pose((scene->pose + 1) % scene->pose_count()), flying = false;
        if (keys.pressed(GLFW_KEY_HOME)) scene->reset_to_pose(std::max(scene->pose, 0)), flying = false;
        if (keys.pressed(GLFW_KEY_G)) s.show_gui = !s.show_gui;
        if (keys.pressed(GLFW_KEY_T)) s.show_timings = !s.show_timings;
        for (int k = 0; k <= 9; ++k)
          if (keys.pressed(GLFW_KEY_0 + k)) s.buffer_view = k;
        if (keys.pressed(GLFW_KEY_ESCAPE)) glfwSetWindowShouldClose(window, GLFW_TRUE);
        if (keys.pressed(GLFW_KEY_P)) want_shot = true;
        if (keys.pressed(GLFW_KEY_U)) want_visit = true;
        if (keys.pressed(GLFW_KEY_C)) want_polyps = true, polyp_visit = int(polyp_at);
      }
      if (want_polyps) {
        want_polyps = false;
        std::string why;
        if (!scene->find_polyps(why)) {
          message = "cannot find polyp candidates: " + why, message_until = now + 6, polyp_visit = -1;
        } else if (polyp_visit >= 0) {
          const auto& list = scene->polyp_candidates();
          if (list.empty()) {
            message = "no polyp candidates", message_until = now + 6;
          } else {
            const std::size_t k = std::size_t(polyp_visit) % list.size();
            scene->visit_polyp(k, true);
            flying = false, polyp_at = k + 1;
            char text[160];
            std::snprintf(text, sizeof text, "polyp candidate %zu: score %.2f, %.1f mm%s, at %.0f mm along the centreline%s", k + 1,
                          list[k].score, list[k].diameter_mm, list[k].near_resolution ? " (a head smaller than the scan resolves)" : "",
                          list[k].arc_mm, list[k].under_fluid ? ", under fluid" : list[k].at_fluid_line ? ", at the fluid line" : "");
            message = text, message_until = now + 6;
          }
        }
        polyp_visit = -1;
      }
      if (want_visit) {
        want_visit = false;
        std::string why;
        WallPatch p;
        if (!scene->track_seen(why)) message = "cannot track what is seen: " + why;
        else if (scene->visit_next_unseen(&p, true)) {
          flying = false;
          char text[160];
          std::snprintf(text, sizeof text, "an unseen patch of %.0f mm^2 at %.0f mm along the centreline%s", p.area_mm2, p.arc_mm,
                        p.under_fluid ? ", under fluid" : "");
          message = text;
        } else {
          message = "no unseen patch of at least 100 mm^2 left";
        }
        message_until = now + 6;
      }
      if (want_shot) {
        want_shot = false;
        {
          char name[64], camera[64];
          std::snprintf(name, sizeof name, "endocast-%03d.png", ++shots);
          std::snprintf(camera, sizeof camera, "endocast-%03d.camera.json", shots);
          try {
            write_png(name, std::uint32_t(fw), std::uint32_t(fh), 3, scene->frames->read_colour().data());
            detail::write_text_file(camera, camera_json(scene->current_camera()) + "\n");  // to come back to this view
            message = std::string("wrote ") + name + " and " + camera;
          } catch (const std::exception& e) {
            message = e.what();
          }
          message_until = now + 4;
        }
      }
      if (scene->advance_visit(dt)) flying = false;  // on the way to an unseen patch
      else if (flying) scene->fly(dt);

      if (s.show_timings && (!scripted || o.with_gui)) {
        // the overlay: top right, see-through, never in the way of the mouse
        const PassTimes& t = scene->frames->times();
        ImGui::SetNextWindowPos(ImVec2(float(fw) - 10, 10), ImGuiCond_Always, ImVec2(1, 0));
        ImGui::SetNextWindowBgAlpha(0.4f);
        ImGui::Begin("timings", nullptr, ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoInputs |
                                             ImGuiWindowFlags_NoSavedSettings | ImGuiWindowFlags_NoFocusOnAppearing);
        ImGui::Text("frame %.1f ms (%.0f fps)", frame_ms, frame_ms > 0 ? 1000 / frame_ms : 0.0);
        ImGui::Text("rays %.1f ms", t.ray);
        if (!t.ray_ran) ImGui::TextDisabled("  when last run; reused");  // the frame time above did not pay for them
        ImGui::Text("ambient occlusion %.1f ms", t.ambient_occlusion);
        ImGui::Text("shading %.1f ms", t.shading);
        ImGui::TextDisabled("%s", t.ray_timer_query && t.screen_timer_query ? "GL timer queries" : "wall clock around glFinish");
        ImGui::End();
      }
      if (s.show_gui && (!scripted || o.with_gui)) {
        ImGui::SetNextWindowPos(ImVec2(10, 10), ImGuiCond_FirstUseEver);
        ImGui::SetNextWindowSize(ImVec2(440, 0), ImGuiCond_FirstUseEver);
        ImGui::Begin("endocast");
        ImGui::Text("%s, %u x %u G-buffers", scene->name().c_str(), scene->frames->gbuffer_width(), scene->frames->gbuffer_height());
        const char* view = buffer_view_names()[std::size_t(std::clamp(s.buffer_view, 0, 9))];
        if (ImGui::BeginCombo("view", view)) {
          for (int k = 0; k < int(buffer_view_names().size()); ++k)
            if (ImGui::Selectable(buffer_view_names()[std::size_t(k)], k == s.buffer_view)) s.buffer_view = k;
          ImGui::EndCombo();
        }
        tooltip("The shaded picture or one G-buffer (keys 0-9)");
        if (scene->pose_count() > 0) {
          int p = std::max(scene->pose, 0);
          if (ImGui::SliderInt("pose", &p, 0, scene->pose_count() - 1, scene->pose_name(p).c_str())) scene->reset_to_pose(p), flying = false;
          tooltip("Jump to an evaluation pose of the phantom (N: next, Home: back to it)");
        }
        if (scene->has_centreline()) {
          if (ImGui::Checkbox("fly along the centreline", &flying) && flying) scene->start_flight();
          tooltip("Automatic flight (Space): to the caecum, then back to the rectum, turning at either end");
          bool back = scene->flying_retrograde();
          if (ImGui::Checkbox("retrograde (towards the rectum)", &back)) scene->reverse_flight();
          tooltip("The way the flight goes now (B flips it)");
        }
        if (const SeenWall* seen = scene->seen_wall()) {
          ImGui::Text("seen %.1f %% of %.0f cm^2 of wall", 100 * seen->seen_share(), seen->wall_area_mm2() / 100);
          if (ImGui::Button("next unseen patch")) want_visit = true;
          tooltip("Visit the next unseen patch of at least 100 mm^2 ahead along the flight, else the largest (key U)");
        } else if (scene->has_centreline()) {
          if (ImGui::Button("track what is seen")) want_visit = true;
          tooltip("Builds the wall mesh, then marks what each frame shows and tints the rest (key U; seconds on a whole colon)");
        }
        if (scene->has_centreline()) {
          const auto& list = scene->polyp_candidates();
          if (list.empty()) {
            if (ImGui::Button("find polyp candidates")) want_polyps = true;
            tooltip("Finds the candidates on the cleansed wall as `endocast polyps` does (seconds on a whole colon); key C flies to them in turn");
          } else if (ImGui::CollapsingHeader("Polyp candidates", ImGuiTreeNodeFlags_DefaultOpen)) {
            ImGui::TextDisabled("best first; findings go to %s", scene->findings_path().string().c_str());
            for (std::size_t k = 0; k < list.size(); ++k) {
              const PolypCandidate& c = list[k];
              ImGui::PushID(int(k));
              char row[160];
              const int v = scene->verdict(k);
              std::snprintf(row, sizeof row, "%2zu  %.2f  %4.1f mm  %4.0f mm%s%s%s", k + 1, c.score, c.diameter_mm, c.arc_mm,
                            c.under_fluid ? "  fluid" : c.at_fluid_line ? "  fluid line" : "", c.near_resolution ? "  small head" : "",
                            v > 0 ? "  accepted" : v < 0 ? "  rejected" : "");
              if (ImGui::Selectable(row, false, ImGuiSelectableFlags_AllowItemOverlap, ImVec2(260, 0))) want_polyps = true, polyp_visit = int(k);
              tooltip("Fly there and look at it (key C: the next one)");
              ImGui::SameLine();
              const bool accept = ImGui::SmallButton("accept");
              ImGui::SameLine();
              const bool reject = ImGui::SmallButton("reject");
              if (accept || reject) {
                try {
                  scene->record_verdict(k, accept);
                  message = "wrote " + scene->findings_path().string();
                } catch (const std::exception& e) {
                  message = e.what();
                }
                message_until = now + 4;
              }
              ImGui::PopID();
            }
          }
        }
        if (ImGui::Button("screenshot")) want_shot = true;
        tooltip("Writes endocast-NNN.png in the current directory (key P)");
        ImGui::SameLine();
        if (ImGui::Button("save settings")) {
          if (o.no_settings || settings_path.empty()) {
            message = o.no_settings ? "settings files are off (--no-settings)" : "no settings path (HOME is not set): use --settings FILE";
          } else {
            try {
              save_settings(settings_path, s);
              message = "saved " + settings_path.string();
            } catch (const std::exception& e) {
              message = e.what();
            }
          }
          message_until = now + 4;
        }
        tooltip("Settings are also saved on exit");
        settings_widgets(s);
        if (ImGui::CollapsingHeader("Colours")) {  // what the picture's colours mean (docs/viewer.md, "Colours")
          ImGui::TextWrapped("pink: mucosa, dark red: its vessels; pale blue, see-through: tagged fluid (translucency); "
                             "blue tint: wall reconstructed under tagged material (mask_colouring); green: polyp-like caps "
                             "(polyp_enhancement); magenta: wall not yet seen (unseen_tint, while tracking); yellow, green, red ring: a polyp "
                             "candidate, open, accepted, rejected; grey square: "
                             "the MPR plane in HU; black: no surface (the eye in tissue, or nothing in view).");
        }
        if (now < message_until && !message.empty()) ImGui::TextWrapped("%s", message.c_str());
        ImGui::End();
      }
      try {
        std::string cleansed;  // said once: when made, or why it cannot be
        const bool cleansed_ok = scene->prepare_cleansed_plane(cleansed);
        if (!cleansed.empty() && cleansed != cleansed_said) {
          if (cleansed_ok) std::printf("%s\n", cleansed.c_str());
          else cli::print_message("endocast-viewer: warning: %s\n", cleansed.c_str());
          message = cleansed, message_until = now + 6, cleansed_said = cleansed;
        }
        const Camera camera = scene->current_camera();
        const std::vector<double> key = ray_key(camera, s);
        // a moving camera renders coarser and catches up when it stops (never in scripted runs)
        const bool moving = !scripted && !last_key.empty() && key != last_key;
        Settings frame_settings = s;
        if (moving) frame_settings.render_scale = std::max(0.05f, s.render_scale * s.motion_scale);
        const bool rays_changed = key != last_key;
        scene->frames->render(camera, frame_settings, std::uint32_t(fw), std::uint32_t(fh), rays_changed);
        if ((rays_changed || tint_stale) && scene->seen_wall()) {
          const bool refresh = now - tint_refreshed > 0.25;  // the tint at most four times a second
          scene->mark_seen(camera, refresh);
          if (refresh) tint_refreshed = now;
          tint_stale = !refresh;
        }
        last_key = key;
      } catch (const std::exception& e) {
        problem = e.what();
        if (scripted) break;
      }
      glBlitNamedFramebuffer(scene->frames->framebuffer(), 0, 0, 0, fw, fh, 0, 0, fw, fh, GL_COLOR_BUFFER_BIT, GL_NEAREST);
      if (!scene->polyp_candidates().empty() && (!scripted || o.with_gui)) {
        // the candidates' marks, under the GUI's windows; framebuffer pixels to ImGui's points
        const ImVec2 display = ImGui::GetIO().DisplaySize;
        const float to_x = fw > 0 ? display.x / float(fw) : 1.0f, to_y = fh > 0 ? display.y / float(fh) : 1.0f;
        ImDrawList* draw = ImGui::GetBackgroundDrawList();
        for (const Scene::PolypMark& m : scene->polyp_marks(scene->current_camera(), std::uint32_t(fw), std::uint32_t(fh))) {
          const ImU32 colour = m.verdict < 0 ? IM_COL32(230, 40, 40, 255) : m.verdict > 0 ? IM_COL32(40, 220, 40, 255) : IM_COL32(255, 220, 40, 255);
          const ImVec2 at(float(m.pixel.x) * to_x, float(m.pixel.y) * to_y);
          draw->AddCircle(at, float(m.radius_px) * to_x, colour, 48, 2.0f);
          draw->AddText(ImVec2(at.x + float(m.radius_px) * to_x * 0.72f, at.y - float(m.radius_px) * to_y * 0.72f - 12), colour,
                        std::to_string(m.candidate + 1).c_str());
        }
      }
    } else {
      glBindFramebuffer(GL_FRAMEBUFFER, 0);
      glClearColor(0.05f, 0.05f, 0.06f, 1);
      glClear(GL_COLOR_BUFFER_BIT);
      ImGui::SetNextWindowPos(ImVec2(20, 20));
      ImGui::Begin("endocast: cannot show the volume", nullptr, ImGuiWindowFlags_AlwaysAutoResize);
      ImGui::TextWrapped("%s", problem.c_str());
      ImGui::End();
    }
    if (scene) {
      // a black picture says nothing: say why, in the picture and once in the log
      const std::string eye = scene->eye_problem();
      if (eye != eye_problem_said && !eye.empty()) cli::print_message("endocast-viewer: warning: %s\n", eye.c_str());
      eye_problem_said = eye;
      if (!eye.empty()) {
        ImGui::SetNextWindowPos(ImVec2(float(fw) / 2, float(fh) / 2), ImGuiCond_Always, ImVec2(0.5f, 0.5f));
        ImGui::SetNextWindowSize(ImVec2(std::min(480.0f, float(fw) - 20), 0));
        ImGui::Begin("eye", nullptr, ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoInputs | ImGuiWindowFlags_NoSavedSettings);
        ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(1.0f, 0.55f, 0.4f, 1.0f));
        ImGui::TextWrapped("%s", eye.c_str());
        ImGui::PopStyleColor();
        ImGui::End();
      }
    }
    if (!problem.empty() && scene) {
      ImGui::SetNextWindowPos(ImVec2(20, float(fh) - 80));
      ImGui::Begin("problem", nullptr, ImGuiWindowFlags_AlwaysAutoResize);
      ImGui::TextWrapped("%s", problem.c_str());
      ImGui::End();
    }
    ImGui::Render();
    glViewport(0, 0, fw, fh);
    ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
    if (scripted && scene && ++frames_done >= o.frames) {
      Options out = o;
      out.width = std::uint32_t(fw), out.height = std::uint32_t(fh);
      if (o.with_gui) {
        // the window as a person sees it: the back buffer, bottom row first
        std::vector<std::uint8_t> rgb(std::size_t(fw) * std::size_t(fh) * 3), rows(rgb.size());
        glPixelStorei(GL_PACK_ALIGNMENT, 1);
        glReadBuffer(GL_BACK);
        glReadPixels(0, 0, fw, fh, GL_RGB, GL_UNSIGNED_BYTE, rgb.data());
        const std::size_t row = std::size_t(fw) * 3;
        for (int y = 0; y < fh; ++y) std::copy_n(&rgb[std::size_t(fh - 1 - y) * row], row, &rows[std::size_t(y) * row]);
        write_png(o.screenshot, std::uint32_t(fw), std::uint32_t(fh), 3, rows.data());
        std::printf("wrote %s (%d x %d, with the GUI)\n", o.screenshot.string().c_str(), fw, fh);
      } else {
        write_outputs(*scene, out);
      }
      break;
    }
    glfwSwapBuffers(window);
  }
  if (!problem.empty()) {
    cli::print_message("endocast-viewer: %s\n", problem.c_str());
    status = 1;
  }
  if (scene && !scripted && !o.no_settings && !settings_path.empty()) {
    try {
      save_settings(settings_path, scene->settings);
    } catch (const std::exception& e) {
      cli::print_message("endocast-viewer: %s\n", e.what());
    }
  }
  scene.reset();
  ImGui_ImplOpenGL3_Shutdown();
  ImGui_ImplGlfw_Shutdown();
  ImGui::DestroyContext();
  glfwDestroyWindow(window);
  glfwTerminate();
  return status;
}

}  // namespace endocast::viewer
