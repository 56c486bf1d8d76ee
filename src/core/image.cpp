#include "vireskill/core/image.hpp"

#include <stb_image.h>
#include <stb_image_write.h>

#include <climits>
#include <memory>

namespace vireskill {

Result<std::vector<std::uint8_t>> encode_png(const Frame& frame) {
  if (!frame.well_formed())
    return make_error(ErrorCode::invalid_argument, "frame is not a well-formed RGB image (" +
                                                       std::to_string(frame.width) + "x" + std::to_string(frame.height) +
                                                       ", " + std::to_string(frame.rgb.size()) + " bytes)");
  std::vector<std::uint8_t> out;
  auto sink = [](void* ctx, void* data, int size) {
    auto* v = static_cast<std::vector<std::uint8_t>*>(ctx);
    const auto* p = static_cast<const std::uint8_t*>(data);
    v->insert(v->end(), p, p + size);
  };
  if (!stbi_write_png_to_func(sink, &out, frame.width, frame.height, 3, frame.rgb.data(), frame.width * 3))
    return make_error(ErrorCode::internal, "PNG encoding failed");
  return out;
}

Result<Frame> decode_png(std::span<const std::uint8_t> png) {
  if (png.empty() || png.size() > static_cast<std::size_t>(INT_MAX))
    return make_error(ErrorCode::parse_error, "not a PNG image (" + std::to_string(png.size()) + " bytes)");
  int width = 0, height = 0, channels = 0;
  std::unique_ptr<stbi_uc, void (*)(void*)> pixels(
      stbi_load_from_memory(png.data(), static_cast<int>(png.size()), &width, &height, &channels, 3), stbi_image_free);
  if (!pixels) {
    const char* why = stbi_failure_reason();
    return make_error(ErrorCode::parse_error, std::string("not a PNG image: ") + (why ? why : "unreadable"));
  }
  Frame f;
  f.width = width;
  f.height = height;
  f.rgb.assign(pixels.get(), pixels.get() + static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 3);
  return f;
}


}  // namespace vireskill
