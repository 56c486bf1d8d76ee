#include "vireskill/loop/information_contract.hpp"

namespace vireskill::loop {

std::string_view to_string(FailureView view) noexcept {
  switch (view) {
    case FailureView::nothing: return "nothing";
    case FailureView::outcome: return "outcome";
    case FailureView::last_frame: return "last_frame";
    case FailureView::step_summaries: return "step_summaries";
    case FailureView::video: return "video";
  }
  return "unknown";
}

Result<InformationContract> information_contract(std::string_view strategy) {
  InformationContract c;  // vireskill and vireskill-no-transfer: everything but a memory they do not keep
  c.memory = false;
  if (strategy == "vireskill" || strategy == "vireskill-no-transfer") return c;
  InformationContract none;
  none.sees = FailureView::nothing;
  none.error_text = none.step = none.kind = none.cause = none.explanation = none.structured = none.objects =
      none.memory = none.evidence = false;
  if (strategy == "voxposer") return none;
  InformationContract retry = none;  // that it failed, and what the executor said
  retry.sees = FailureView::outcome;
  retry.error_text = true;
  if (strategy == "retry") return retry;
  if (strategy == "reflexion") {  // the last frame, the error, its own reflection and memory; no localisation
    InformationContract r = retry;
    r.sees = FailureView::last_frame;
    r.cause = r.explanation = r.memory = r.evidence = true;
    return r;
  }
  if (strategy == "reflect") {  // step summaries and the first failed subgoal
    InformationContract r = retry;
    r.sees = FailureView::step_summaries;
    r.step = r.cause = r.explanation = r.evidence = true;
    return r;
  }
  return make_error(ErrorCode::invalid_argument, "no information contract for strategy '" + std::string(strategy) + "'");
}

Diagnosis filter_diagnosis(const Diagnosis& d, const InformationContract& c) {
  Diagnosis out;
  if (c.error_text) {
    out.error_code = d.error_code;
    out.error_message = d.error_message;
  }
  if (c.step) {
    out.step_index = d.step_index;
    out.chunk_index = d.chunk_index;
  }
  // A code error is what the executor's error says; without the error text
  // nothing tells a code error from an execution failure.
  if (c.kind || (c.error_text && d.kind == DiagnosisKind::code_error)) out.kind = d.kind;
  if (c.cause) out.cause = d.cause;
  if (c.explanation) out.explanation = d.explanation;
  if (c.structured) {
    out.expected = d.expected;
    out.observed = d.observed;
    out.measured = d.measured;
  }
  if (c.objects) out.objects = d.objects;
  if (c.memory) out.earlier_reflections = d.earlier_reflections;
  if (c.evidence) out.evidence_frames = d.evidence_frames;
  return out;
}

}  // namespace vireskill::loop
