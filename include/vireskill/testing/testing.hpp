#pragma once
// Fakes for users' own tests (link vireskill::vireskill; nothing else needed).
#include "vireskill/testing/example_skills.hpp"
#include "vireskill/testing/fake_environment.hpp"
#include "vireskill/testing/in_memory_skill_store.hpp"
#include "vireskill/testing/scripted_model.hpp"
#include "vireskill/testing/spies.hpp"
