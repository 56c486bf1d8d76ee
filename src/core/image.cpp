#include "vireskill/core/image.hpp"

#include <stb_image_write.h>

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


}  // namespace vireskill
