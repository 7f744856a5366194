// A whole render of a scene: one camera fitted to all of it (or one following the figures), the floor under
// it, and every frame drawn into a video (mp4, gif) or a contact sheet (png).
// chor render and the studio's MP4 export both come here.
#pragma once
#include <cstddef>
#include <filesystem>
#include <functional>

#include "render/camera.hpp"
#include "render/stick_figure.hpp"

namespace chor::render {

struct View {
  int width = 640, height = 480;
  double yaw = 30;         // degrees around the vertical, from the first figure's front (or the world's)
  bool world_yaw = false;  // yaw measured in the world: 0 looks from +Z
  double elevation = 15;   // degrees above the horizon
  bool orthographic = false;
  double trail_seconds = 1;  // with trail joints set on the figures
  bool trails = false;
  int sheet = 12;  // frames on a PNG contact sheet
  CameraMode camera = CameraMode::Auto;
};

// Writes `out` (its extension picks mp4, gif or png) and returns the frames
// drawn. `progress(t, frames)` is called after each frame of a video.
std::size_t render_scene(const Scene& scene, const std::filesystem::path& out, const View& view,
                         const std::function<void(std::size_t, std::size_t)>& progress = {});

}  // namespace chor::render
