#pragma once
// Symbol visibility for vireskill::mujoco (a separate shared library).

#if defined(_WIN32)
#  define VIRESKILL_SIM_EXPORT
#else
#  define VIRESKILL_SIM_EXPORT __attribute__((visibility("default")))
#endif
