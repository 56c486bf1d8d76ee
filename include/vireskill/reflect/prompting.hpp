#pragma once
// What the model-based reflectors (VideoReflector, LastFrameReflector,
// SceneSummaryReflector) share in their public surface: how a camera frame
// becomes a prompt image, and the version of their prompt templates.

#include <string_view>

#include "vireskill/core/error.hpp"
#include "vireskill/core/frame.hpp"
#include "vireskill/core/language_model.hpp"
#include "vireskill/export.hpp"

namespace vireskill::reflect {

/// The version of the reflectors' prompt templates (src/reflect/reflector_prompts.cpp),
/// e.g. "reflect-prompts/1". Recorded calls made with other templates do not replay.
[[nodiscard]] VIRESKILL_EXPORT std::string_view reflector_prompt_version() noexcept;

/// The frame shrunk to fit in max_width x max_height, keeping its aspect
/// ratio (area average; each side at least 1 pixel). A frame that already
/// fits is returned unchanged; frames are never enlarged.
/// invalid_argument for a malformed frame or a non-positive bound.
[[nodiscard]] VIRESKILL_EXPORT Result<Frame> fit_frame(const Frame& frame, int max_width, int max_height);

/// fit_frame, then encode_png: the image a reflector puts into a prompt.
[[nodiscard]] VIRESKILL_EXPORT Result<Image> prompt_image(const Frame& frame, int max_width, int max_height);

}  // namespace vireskill::reflect
