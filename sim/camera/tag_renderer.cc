#include "sim/camera/tag_renderer.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace ostnav::sim {
namespace {

void CheckOptions(const RenderOptions& options) {
  CheckRenderOptions(options);
  if (options.white_margin_cells < 0)
    throw std::invalid_argument("RenderOptions.white_margin_cells must be >= 0");
}

// Fraction of the pixel square centred on (x, y) that the rectangle covers.
double PixelCoverage(int x, int y, const Occluder& o) {
  const double w = std::max(0.0, std::min(x + 0.5, o.x1) - std::max(x - 0.5, o.x0));
  const double h = std::max(0.0, std::min(y + 0.5, o.y1) - std::max(y - 0.5, o.y0));
  return w * h;
}

bool Inside(const Eigen::Vector2d& p, const Occluder& o) {
  return p.x() >= o.x0 && p.x() <= o.x1 && p.y() >= o.y0 && p.y() <= o.y1;
}

}  // namespace

TagRenderer::TagRenderer(SimCamera camera, std::string family)
    : plane_(std::move(camera)), family_(std::move(family)) {
  MakeTagBitmap(family_, 0);  // checks the family name
}

const TagBitmap& TagRenderer::Bitmap(int id) {
  auto it = bitmaps_.find(id);
  if (it == bitmaps_.end()) it = bitmaps_.emplace(id, MakeTagBitmap(family_, id)).first;
  return it->second;
}

Eigen::Vector2d TagRenderer::Project(const Eigen::Vector3d& point_in_camera) const {
  return plane_.Project(point_in_camera);
}

RenderedFrame TagRenderer::Render(const std::vector<SimTagBody>& bodies,
                                  const RenderOptions& options) {
  CheckOptions(options);
  const int width = camera().width;
  const int height = camera().height;
  ReflectanceImage light(width, height, options.background_reflectance);

  RenderedFrame frame;
  for (const SimTagBody& body : bodies) {
    for (const SimTag& tag : body.tags) {
      if (!(tag.size_mm > 0)) throw std::invalid_argument("SimTag.size_mm must be positive");
      Bitmap(tag.id);  // checks the id
      TagTruth truth;
      truth.body = body.name;
      truth.id = tag.id;
      truth.size_mm = tag.size_mm;
      truth.tag_to_camera = body.body_to_camera * tag.tag_to_body;
      const double h = tag.size_mm / 2;
      const std::array<Eigen::Vector3d, 4> corners_in_tag = {
          Eigen::Vector3d(-h, h, 0), Eigen::Vector3d(h, h, 0), Eigen::Vector3d(h, -h, 0),
          Eigen::Vector3d(-h, -h, 0)};
      bool corners_visible = true;
      for (int i = 0; i < 4; ++i) {
        const Eigen::Vector3d c = truth.tag_to_camera * corners_in_tag[i];
        if (c.z() <= 1e-6) {
          corners_visible = false;
          truth.corners_px[i] = Eigen::Vector2d::Constant(std::nan(""));
          continue;
        }
        truth.corners_px[i] = Project(c);
        if (truth.corners_px[i].x() < 0 || truth.corners_px[i].y() < 0 ||
            truth.corners_px[i].x() > width - 1 || truth.corners_px[i].y() > height - 1)
          corners_visible = false;
      }
      truth.in_view = corners_visible;
      frame.tags.push_back(truth);
    }
  }

  // Paint the plates far to near, so nearer plates cover farther ones.
  std::vector<std::size_t> order(frame.tags.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return frame.tags[a].tag_to_camera.translation().z() >
           frame.tags[b].tag_to_camera.translation().z();
  });
  for (std::size_t index : order) {
    TagTruth& truth = frame.tags[index];
    const TagBitmap& bitmap = Bitmap(truth.id);
    const Rigid3& tag_to_camera = truth.tag_to_camera;
    const double cell_mm = truth.size_mm / bitmap.width_at_border;
    const double plate_half_mm =
        cell_mm * std::max(bitmap.total_width / 2.0,
                           bitmap.width_at_border / 2.0 + options.white_margin_cells);
    const double bitmap_origin_mm = -cell_mm * bitmap.total_width / 2.0;
    if (!PlaneRenderer::FacesCamera(tag_to_camera)) {
      truth.in_view = false;
      continue;
    }
    const std::optional<PixelBox> box = plane_.OutlineBox(
        tag_to_camera, {-plate_half_mm, plate_half_mm, -plate_half_mm, plate_half_mm});
    if (!box) {  // part of the plate is behind the camera
      truth.in_view = false;
      continue;
    }
    const auto plate_at = [&](double u, double v) {
      if (std::abs(u) > plate_half_mm || std::abs(v) > plate_half_mm) return -1.0;  // off it
      const int column = static_cast<int>(std::floor((u - bitmap_origin_mm) / cell_mm));
      const int cell_row = static_cast<int>(std::floor((v - bitmap_origin_mm) / cell_mm));
      const bool on_bitmap = column >= 0 && column < bitmap.total_width && cell_row >= 0 &&
                             cell_row < bitmap.total_width;
      return on_bitmap ? bitmap.at(column, cell_row) / 255.0 : 1.0;  // the margin is white
    };
    plane_.Paint(tag_to_camera, *box, options.supersampling, plate_at, light);
  }

  // Occluders are nearer than every tag.
  for (const Occluder& occluder : options.occluders) {
    const int ox0 = std::max(0, static_cast<int>(std::floor(occluder.x0)));
    const int oy0 = std::max(0, static_cast<int>(std::floor(occluder.y0)));
    const int ox1 = std::min(width - 1, static_cast<int>(std::ceil(occluder.x1)));
    const int oy1 = std::min(height - 1, static_cast<int>(std::ceil(occluder.y1)));
    for (int y = oy0; y <= oy1; ++y) {
      float* row = light.row(y);
      for (int x = ox0; x <= ox1; ++x) {
        const double c = PixelCoverage(x, y, occluder);
        row[x] = static_cast<float>(row[x] * (1 - c) + occluder.reflectance * c);
      }
    }
  }
  for (TagTruth& truth : frame.tags) {
    if (options.occluders.empty()) break;
    // Sample the black square on a 20x20 grid and count the samples under an occluder.
    constexpr int kGrid = 20;
    int covered = 0, seen = 0;
    for (int i = 0; i < kGrid; ++i) {
      for (int j = 0; j < kGrid; ++j) {
        const Eigen::Vector3d p_tag(truth.size_mm * ((i + 0.5) / kGrid - 0.5),
                                    truth.size_mm * ((j + 0.5) / kGrid - 0.5), 0);
        const Eigen::Vector3d p = truth.tag_to_camera * p_tag;
        if (p.z() <= 1e-3) continue;
        ++seen;
        const Eigen::Vector2d px = Project(p);
        for (const Occluder& occluder : options.occluders) {
          if (Inside(px, occluder)) {
            ++covered;
            break;
          }
        }
      }
    }
    truth.occluded_fraction = seen > 0 ? static_cast<double>(covered) / seen : 0;
  }

  frame.image = Expose(light, options);
  return frame;
}

}  // namespace ostnav::sim
