# The planner's prompt templates (src/planning/prompts/*.txt), embedded into
# the library at build time (cmake/EmbedResources.cmake). Lookup:
# vireskill::planning_detail::prompt_resource("planner") (prompt_templates.hpp).
include(EmbedResources)
file(GLOB _vireskill_prompts CONFIGURE_DEPENDS ${CMAKE_CURRENT_LIST_DIR}/prompts/*.txt)
list(SORT _vireskill_prompts)
vireskill_embed_resources(vireskill
  OUTPUT ${PROJECT_BINARY_DIR}/generated/src/planning/prompt_resources.cpp
  NAMESPACE vireskill::planning_detail
  FUNCTION prompt_resource
  FILES ${_vireskill_prompts})
