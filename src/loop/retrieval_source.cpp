#include "vireskill/loop/retrieval_source.hpp"

namespace vireskill::loop {

ExampleSource retriever_examples(Retriever& retriever, int k, double task_threshold) {
  return [&retriever, k, task_threshold](const RetrievalRequest& request) -> Result<std::vector<RetrievedExample>> {
    if (!request.task) return make_error(ErrorCode::invalid_argument, "retrieval request without a task");
    if (auto r = retriever.sync(); !r) return r.error();
    RetrievalQuery q;
    q.task_id = request.task->id;
    q.task_description = request.task->description;
    if (request.failed_plan) q.failed_plan = *request.failed_plan;
    q.k = k;
    q.task_threshold = task_threshold;
    q.skill_transfer = request.transfer;
    q.other_tasks_as_of = request.other_tasks_as_of;
    q.own_task_as_of = request.other_tasks_as_of;  // the same memory P_{i-1}, own task included
    auto hits = retriever.retrieve(q);
    if (!hits) return hits.error();
    return to_examples(*hits);
  };
}

}  // namespace vireskill::loop
