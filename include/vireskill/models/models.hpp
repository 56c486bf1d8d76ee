#pragma once
// The models module: the OpenAI-compatible client, its configuration, the
// call log and replay.
#include "vireskill/models/call_log.hpp"
#include "vireskill/models/model_config.hpp"
#include "vireskill/models/openai_client.hpp"
#include "vireskill/models/openai_wire.hpp"
