#include "vireskill/reflect/prompting.hpp"

#include <algorithm>
#include <cmath>

#include "vireskill/core/image.hpp"

namespace vireskill::reflect {

Result<Frame> fit_frame(const Frame& frame, int max_width, int max_height) {
  if (!frame.well_formed()) return make_error(ErrorCode::invalid_argument, "fit_frame: the frame is malformed");
  if (max_width < 1 || max_height < 1)
    return make_error(ErrorCode::invalid_argument, "fit_frame: the bounds must be positive, got " +
                                                       std::to_string(max_width) + "x" + std::to_string(max_height));
  if (frame.width <= max_width && frame.height <= max_height) return frame;
  const double scale = std::min(static_cast<double>(max_width) / frame.width,
                                static_cast<double>(max_height) / frame.height);
  Frame out;
  out.width = std::clamp(static_cast<int>(std::lround(frame.width * scale)), 1, max_width);
  out.height = std::clamp(static_cast<int>(std::lround(frame.height * scale)), 1, max_height);
  out.timestamp = frame.timestamp;
  out.step_index = frame.step_index;
  out.rgb.resize(static_cast<std::size_t>(out.width) * out.height * 3);
  // Area average: output pixel (x, y) covers source columns [x0, x1) and rows [y0, y1).
  const auto span = [](int i, int out_n, int in_n) {
    const long long a = static_cast<long long>(i) * in_n / out_n;
    const long long b = static_cast<long long>(i + 1) * in_n / out_n;
    return std::pair<int, int>{static_cast<int>(a), static_cast<int>(std::max(b, a + 1))};
  };
  for (int y = 0; y < out.height; ++y) {
    const auto [y0, y1] = span(y, out.height, frame.height);
    for (int x = 0; x < out.width; ++x) {
      const auto [x0, x1] = span(x, out.width, frame.width);
      unsigned long sum[3] = {0, 0, 0};
      for (int sy = y0; sy < y1; ++sy)
        for (int sx = x0; sx < x1; ++sx)
          for (int c = 0; c < 3; ++c)
            sum[c] += frame.rgb[(static_cast<std::size_t>(sy) * frame.width + sx) * 3 + c];
      const unsigned long n = static_cast<unsigned long>(y1 - y0) * static_cast<unsigned long>(x1 - x0);
      for (int c = 0; c < 3; ++c)
        out.rgb[(static_cast<std::size_t>(y) * out.width + x) * 3 + c] = static_cast<std::uint8_t>((sum[c] + n / 2) / n);
    }
  }
  return out;
}

Result<Image> prompt_image(const Frame& frame, int max_width, int max_height) {
  auto fitted = fit_frame(frame, max_width, max_height);
  if (!fitted) return std::move(fitted).error();
  auto png = encode_png(*fitted);
  if (!png) return std::move(png).error();
  Image img;
  img.mime_type = "image/png";
  img.bytes = std::move(*png);
  return img;
}

}  // namespace vireskill::reflect
