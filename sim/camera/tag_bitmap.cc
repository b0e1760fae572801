#include "sim/camera/tag_bitmap.h"

#include <apriltag/apriltag.h>
#include <apriltag/common/image_u8.h>
#include <apriltag/tag16h5.h>
#include <apriltag/tag25h9.h>
#include <apriltag/tag36h11.h>
#include <apriltag/tagStandard41h12.h>

#include <cstdlib>
#include <functional>
#include <memory>
#include <stdexcept>

namespace ostnav::sim {
namespace {

struct FamilyDeleter {
  std::function<void(apriltag_family_t*)> destroy;
  void operator()(apriltag_family_t* family) const { destroy(family); }
};
using FamilyPtr = std::unique_ptr<apriltag_family_t, FamilyDeleter>;

FamilyPtr CreateFamily(const std::string& name) {
  if (name == "tag36h11") return FamilyPtr(tag36h11_create(), {tag36h11_destroy});
  if (name == "tag25h9") return FamilyPtr(tag25h9_create(), {tag25h9_destroy});
  if (name == "tag16h5") return FamilyPtr(tag16h5_create(), {tag16h5_destroy});
  if (name == "tagStandard41h12")
    return FamilyPtr(tagStandard41h12_create(), {tagStandard41h12_destroy});
  throw std::invalid_argument("unknown tag family '" + name +
                              "' (known: tag36h11, tag25h9, tag16h5, tagStandard41h12)");
}

}  // namespace

int TagFamilySize(const std::string& family) {
  return static_cast<int>(CreateFamily(family)->ncodes);
}

TagBitmap MakeTagBitmap(const std::string& family, int id) {
  const FamilyPtr tag_family = CreateFamily(family);
  if (id < 0 || id >= static_cast<int>(tag_family->ncodes)) {
    std::string message = "tag id ";
    message += std::to_string(id);
    message += " is outside ";
    message += family;
    message += " (0..";
    message += std::to_string(tag_family->ncodes - 1);
    message += ")";
    throw std::invalid_argument(message);
  }
  image_u8_t* image = apriltag_to_image(tag_family.get(), id);
  TagBitmap bitmap;
  bitmap.family = family;
  bitmap.id = id;
  bitmap.total_width = tag_family->total_width;
  bitmap.width_at_border = tag_family->width_at_border;
  bitmap.cells.resize(static_cast<std::size_t>(bitmap.total_width) * bitmap.total_width);
  for (int row = 0; row < bitmap.total_width; ++row) {
    for (int column = 0; column < bitmap.total_width; ++column) {
      bitmap.cells[row * bitmap.total_width + column] =
          image->buf[row * image->stride + column] > 127 ? 255 : 0;
    }
  }
  // Debian's libapriltag exports only apriltag_* and tag*, not image_u8_destroy; the library
  // allocates the image and its pixels with calloc, so free() is what image_u8_destroy does.
  std::free(image->buf);
  std::free(image);
  return bitmap;
}

}  // namespace ostnav::sim
