#pragma once
// Camera frames recorded during execution.

#include <cstdint>
#include <vector>

namespace vireskill {

/// An RGB image (row-major, top row first, 3 bytes per pixel) with the plan
/// step that was executing when it was taken (-1 outside any step).
struct Frame {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;
  double timestamp = 0.0;  ///< seconds since reset
  int step_index = -1;

  [[nodiscard]] bool well_formed() const {
    return width > 0 && height > 0 && rgb.size() == static_cast<std::size_t>(width) * height * 3;
  }
};

}  // namespace vireskill
