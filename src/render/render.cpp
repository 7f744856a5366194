#include "render/render.hpp"

#include <algorithm>
#include <cmath>

#include "render/camera.hpp"
#include "render/video.hpp"

namespace chor::render {

std::size_t render_scene(const Scene& scene, const std::filesystem::path& out, const View& view,
                         const std::function<void(std::size_t, std::size_t)>& progress) {
  const OutputKind kind = output_kind(out);
  // The yaw is from the first figure's front, so that a default render shows faces, not backs.
  const double yaw = view.world_yaw ? view.yaw : view.yaw + facing_yaw_deg(scene.figures.front().clip);
  const std::vector<Camera> cameras =
      camera_track(scene.clips(), scene.fps,
                   {view.width, view.height, yaw, view.elevation, view.orthographic, CameraSettings{}.margin}, view.camera);
  auto camera = [&](std::size_t t) -> const Camera& { return cameras[std::min(t, cameras.size() - 1)]; };
  const Floor floor = floor_under(scene);
  Style style;
  if (view.trails) style.trail_frames = static_cast<std::size_t>(std::max(1L, std::lround(view.trail_seconds * scene.fps)));
  if (kind == OutputKind::Png) {
    const std::vector<std::size_t> frames = sheet_frames(scene.frames(), static_cast<std::size_t>(view.sheet));
    write_contact_sheet(out, frames, view.width, view.height, [&](cairo_t* cr, std::size_t t) {
      Style cell = style;
      cell.legend = t == frames.front();  // once a sheet is enough
      draw_frame(cr, camera(t), scene, floor, t, cell);
    });
    return frames.size();
  }
  encode_video(out, kind, {view.width, view.height, scene.fps, scene.frames()}, [&](cairo_t* cr, std::size_t t) {
    draw_frame(cr, camera(t), scene, floor, t, style);
    if (progress) progress(t, scene.frames());
  });
  return scene.frames();
}

}  // namespace chor::render
