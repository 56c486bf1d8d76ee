#pragma once
// The example source the paper's method uses: formula R over the skill memory.

#include "vireskill/loop/strategy.hpp"
#include "vireskill/memory/retriever.hpp"

namespace vireskill::loop {

/// An ExampleSource backed by a Retriever (not owned; must outlive the
/// source). Each request refreshes the index from the store first, so skills
/// stored since the last call are seen; `k` examples at most.
[[nodiscard]] VIRESKILL_EXPORT ExampleSource retriever_examples(Retriever& retriever, int k = 4,
                                                                double task_threshold = 0.5);

}  // namespace vireskill::loop
