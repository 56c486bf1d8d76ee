#include "vireskill/loop/report.hpp"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "core/json_internal.hpp"
#include "loop/records_json.hpp"
#include "vireskill/core/encoding.hpp"
#include "vireskill/core/image.hpp"

namespace vireskill::loop {

RunErrors run_errors(const ReportInput& in) {
  RunErrors e;
  for (const auto& run : in.runs) {
    for (const auto& r : run.training.records) e.iterations += r.action == IterationAction::error;
    e.not_diagnosed += run.failures_not_diagnosed();
    for (const auto& s : run.evaluation.scores) e.evaluation_trials += s.errors;
  }
  return e;
}
namespace {
using nlohmann::json;

std::vector<std::string> groups_of(const std::vector<Task>& tasks) {
  std::vector<std::string> groups;
  for (const auto& t : tasks) {
    const std::string g = t.group.empty() ? "ungrouped" : t.group;
    if (std::find(groups.begin(), groups.end(), g) == groups.end()) groups.push_back(g);
  }
  return groups;
}
std::vector<TaskId> tasks_in(const std::vector<Task>& tasks, const std::string& group) {
  std::vector<TaskId> ids;
  for (const auto& t : tasks)
    if ((t.group.empty() ? "ungrouped" : t.group) == group) ids.push_back(t.id);
  return ids;
}
std::string escape(std::string_view s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}
std::string fmt(double v, const char* f = "%.2f") {
  char b[32];
  std::snprintf(b, sizeof b, f, v);
  return b;
}
int training_calls(const StrategyRun& r) {
  int n = 0;
  for (const auto& x : r.training.records) n += x.model_calls();
  return n;
}
int evaluation_calls(const StrategyRun& r) {
  int n = 0;
  for (const auto& s : r.evaluation.scores) n += s.model_calls;
  return n;
}
std::map<std::string, int> failure_kinds(const StrategyRun& r) {
  std::map<std::string, int> k;
  for (const auto& x : r.training.records) {
    if (x.success) continue;
    if (x.error) ++k[std::string(to_string(x.error->code))];
    else if (x.diagnosis) ++k[std::string(to_string(x.diagnosis->kind))];
    else ++k["goal_not_met"];
  }
  return k;
}
// Mean model calls per global training iteration, over tasks.
std::vector<double> calls_per_iteration(const StrategyRun& r, int snapshots) {
  std::vector<double> sum(static_cast<std::size_t>(snapshots), 0.0);
  std::vector<int> n(static_cast<std::size_t>(snapshots), 0);
  for (const auto& x : r.training.records)
    if (x.iteration >= 1 && x.iteration <= snapshots) {
      sum[static_cast<std::size_t>(x.iteration - 1)] += x.model_calls();
      ++n[static_cast<std::size_t>(x.iteration - 1)];
    }
  for (std::size_t i = 0; i < sum.size(); ++i) sum[i] = n[i] ? sum[i] / n[i] : 0.0;
  return sum;
}

const char* kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#7f7f7f"};

std::string svg_curves(const std::string& title, const std::vector<std::pair<std::string, std::vector<double>>>& lines,
                       int snapshots) {
  const int w = 420, h = 260, l = 44, r = 12, t = 28, b = 36;
  const double pw = w - l - r, ph = h - t - b;
  auto x = [&](int k) { return l + (snapshots <= 1 ? 0.0 : pw * (k - 1) / (snapshots - 1)); };
  auto y = [&](double v) { return t + ph * (1.0 - v); };
  std::ostringstream s;
  s << "<svg class=\"curve\" xmlns=\"http://www.w3.org/2000/svg\" width=\"" << w << "\" height=\"" << h
    << "\" viewBox=\"0 0 " << w << ' ' << h << "\" role=\"img\" aria-label=\"" << escape(title) << "\">";
  s << "<text x=\"" << w / 2 << "\" y=\"16\" text-anchor=\"middle\" font-size=\"13\">" << escape(title) << "</text>";
  for (int i = 0; i <= 4; ++i) {
    const double v = i / 4.0;
    s << "<line x1=\"" << l << "\" x2=\"" << w - r << "\" y1=\"" << y(v) << "\" y2=\"" << y(v)
      << "\" stroke=\"#ddd\"/><text x=\"" << l - 6 << "\" y=\"" << y(v) + 4
      << "\" text-anchor=\"end\" font-size=\"10\">" << fmt(v, "%.2f") << "</text>";
  }
  for (int k = 1; k <= snapshots; ++k)
    s << "<text x=\"" << x(k) << "\" y=\"" << h - b + 14 << "\" text-anchor=\"middle\" font-size=\"10\">" << k
      << "</text>";
  s << "<text x=\"" << l + pw / 2 << "\" y=\"" << h - 6 << "\" text-anchor=\"middle\" font-size=\"11\">iteration</text>";
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const char* c = kColours[i % 8];
    s << "<polyline class=\"series\" data-strategy=\"" << escape(lines[i].first) << "\" fill=\"none\" stroke=\"" << c
      << "\" stroke-width=\"2\" points=\"";
    for (std::size_t k = 0; k < lines[i].second.size(); ++k)
      s << x(static_cast<int>(k) + 1) << ',' << y(lines[i].second[k]) << ' ';
    s << "\"/>";
    s << "<rect x=\"" << l + 8 << "\" y=\"" << t + 6 + 14 * i << "\" width=\"10\" height=\"3\" fill=\"" << c
      << "\"/><text x=\"" << l + 22 << "\" y=\"" << t + 10 + 14 * i << "\" font-size=\"10\">"
      << escape(lines[i].first) << "</text>";
  }
  s << "</svg>";
  return s.str();
}

}  // namespace

ResultsTable last_iteration_table(const ReportInput& in) {
  ResultsTable t;
  t.groups = groups_of(in.tasks);
  t.groups.push_back("overall");
  for (const auto& r : in.runs) {
    t.strategies.push_back(r.strategy);
    t.labels.push_back(r.label);
  }
  for (const auto& g : t.groups) {
    const std::vector<TaskId> ids = g == "overall" ? std::vector<TaskId>{} : tasks_in(in.tasks, g);
    std::vector<double> row;
    for (const auto& r : in.runs) {
      const auto curve = r.evaluation.learning_curve(ids);
      row.push_back(curve.empty() ? 0.0 : curve.back());
    }
    t.rate.push_back(std::move(row));
  }
  return t;
}

std::string format_table(const ResultsTable& t) {
  std::size_t gw = 5;
  for (const auto& g : t.groups) gw = std::max(gw, g.size());
  std::ostringstream s;
  s << std::string(gw, ' ');
  for (const auto& st : t.strategies) s << "  " << std::string(std::max<std::size_t>(6, st.size()) - st.size(), ' ') << st;
  s << '\n';
  for (std::size_t i = 0; i < t.groups.size(); ++i) {
    s << t.groups[i] << std::string(gw - t.groups[i].size(), ' ');
    for (std::size_t j = 0; j < t.strategies.size(); ++j) {
      const std::string v = fmt(t.rate[i][j]);
      s << "  " << std::string(std::max<std::size_t>(6, t.strategies[j].size()) - v.size(), ' ') << v;
    }
    s << '\n';
  }
  for (std::size_t j = 0; j < t.strategies.size() && j < t.labels.size(); ++j)
    if (!t.labels[j].empty()) s << "  " << t.strategies[j] << ": " << t.labels[j] << '\n';
  return s.str();
}

std::string report_json(const ReportInput& in, int indent) {
  json j;
  j["schema"] = "vireskill.report/1";
  j["title"] = in.title;
  j["notes"] = in.notes;
  j["config"] = {{"snapshots", in.snapshots}, {"trials", in.trials}, {"seed", in.seed}};
  json tasks = json::array();
  for (const auto& t : in.tasks) tasks.push_back({{"id", t.id}, {"description", t.description}, {"group", t.group}});
  j["tasks"] = tasks;
  json runs = json::array();
  for (const auto& r : in.runs) {
    json by_group = json::object();
    for (const auto& g : groups_of(in.tasks)) by_group[g] = r.evaluation.learning_curve(tasks_in(in.tasks, g));
    json training = json::array();
    for (const auto& x : r.training.records) training.push_back(detail::to_value(x));
    json evaluation = json::array();
    for (const auto& s : r.evaluation.scores) evaluation.push_back(detail::to_value(s));
    runs.push_back({{"strategy", r.strategy},
                    {"label", r.label},
                    {"planner_calls", {{"training", r.training_planner_calls()}, {"evaluation", r.evaluation_planner_calls}}},
                    {"learning_curve", r.evaluation.learning_curve()},
                    {"learning_curve_by_group", by_group},
                    {"model_calls", {{"training", training_calls(r)},
                                     {"evaluation", evaluation_calls(r)},
                                     {"per_iteration", calls_per_iteration(r, in.snapshots)}}},
                    {"failure_kinds", failure_kinds(r)},
                    {"failures_not_diagnosed", r.failures_not_diagnosed()},
                    {"seconds", {{"training", r.training_seconds}, {"evaluation", r.evaluation_seconds}}},
                    {"training_complete", r.training.complete},
                    {"training", training},
                    {"evaluation", evaluation}});
  }
  j["runs"] = runs;
  const ResultsTable t = last_iteration_table(in);
  json rows = json::array();
  for (std::size_t i = 0; i < t.groups.size(); ++i) {
    json row = {{"group", t.groups[i]}};
    for (std::size_t k = 0; k < t.strategies.size(); ++k) row[t.strategies[k]] = t.rate[i][k];
    rows.push_back(row);
  }
  j["last_iteration_table"] = {{"strategies", t.strategies}, {"labels", t.labels}, {"rows", rows}};
  return json_detail::dump(j, indent < 0 ? -1 : indent);
}

std::string report_html(const ReportInput& in) {
  std::ostringstream h;
  h << "<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>" << escape(in.title)
    << "</title><style>body{font-family:sans-serif;margin:24px;color:#222}table{border-collapse:collapse;margin:8px 0}"
       "td,th{border:1px solid #ccc;padding:4px 8px;text-align:right}th{background:#f3f3f3}td.l,th.l{text-align:left}"
       ".curves{display:flex;flex-wrap:wrap;gap:12px}.failure{border:1px solid #ddd;padding:8px;margin:8px 0}"
       ".failure img{width:128px;height:128px;image-rendering:pixelated;margin-right:4px;border:1px solid #eee}"
       "</style></head><body>";
  h << "<h1>" << escape(in.title) << "</h1>";
  if (!in.notes.empty()) h << "<p class=\"notes\">" << escape(in.notes) << "</p>";
  h << "<p>" << in.tasks.size() << " tasks, " << in.runs.size() << " strategies, " << in.snapshots
    << " snapshots, " << in.trials << " evaluation trials per snapshot, seed " << in.seed << ".</p>";

  // Last-iteration table
  const ResultsTable t = last_iteration_table(in);
  h << "<h2>Success rate at the last iteration</h2><table id=\"results\"><tr><th class=\"l\">group</th>";
  for (std::size_t k = 0; k < t.strategies.size(); ++k)
    h << "<th title=\"" << escape(t.labels[k]) << "\">" << escape(t.strategies[k]) << "</th>";
  h << "</tr>";
  for (std::size_t i = 0; i < t.groups.size(); ++i) {
    h << "<tr><td class=\"l\">" << escape(t.groups[i]) << "</td>";
    for (double v : t.rate[i]) h << "<td>" << fmt(v) << "</td>";
    h << "</tr>";
  }
  h << "</table><ul class=\"legend\">";
  for (std::size_t k = 0; k < t.strategies.size(); ++k)
    if (!t.labels[k].empty()) h << "<li><b>" << escape(t.strategies[k]) << "</b>: " << escape(t.labels[k]) << "</li>";
  h << "</ul>";

  // Learning curves: overall and per group
  h << "<h2>Learning curves</h2><div class=\"curves\">";
  auto curves_for = [&](const std::vector<TaskId>& ids) {
    std::vector<std::pair<std::string, std::vector<double>>> lines;
    for (const auto& r : in.runs) lines.emplace_back(r.strategy, r.evaluation.learning_curve(ids));
    return lines;
  };
  h << svg_curves("overall", curves_for({}), in.snapshots);
  for (const auto& g : groups_of(in.tasks)) h << svg_curves(g, curves_for(tasks_in(in.tasks, g)), in.snapshots);
  h << "</div>";

  // Model calls and failure kinds
  h << "<h2>Model calls and failures</h2><table id=\"calls\"><tr><th class=\"l\">strategy</th><th>training calls</th>"
       "<th>evaluation calls</th><th>planner calls (training)</th><th>planner calls (evaluation)</th><th>training s</th><th>evaluation s</th><th class=\"l\">failure kinds (training)</th></tr>";
  for (const auto& r : in.runs) {
    std::string kinds;
    for (const auto& [k, n] : failure_kinds(r)) kinds += (kinds.empty() ? "" : ", ") + k + " " + std::to_string(n);
    h << "<tr><td class=\"l\">" << escape(r.strategy) << "</td><td>" << training_calls(r) << "</td><td>"
      << evaluation_calls(r) << "</td><td>" << r.training_planner_calls() << "</td><td>" << r.evaluation_planner_calls
      << "</td><td>" << fmt(r.training_seconds, "%.1f") << "</td><td>"
      << fmt(r.evaluation_seconds, "%.1f") << "</td><td class=\"l\">" << escape(kinds) << "</td></tr>";
  }
  h << "</table>";

  // Per-task details
  h << "<h2>Per task</h2><table id=\"tasks\"><tr><th class=\"l\">task</th><th class=\"l\">group</th>";
  for (const auto& r : in.runs) h << "<th>" << escape(r.strategy) << "</th>";
  h << "</tr>";
  for (const auto& task : in.tasks) {
    h << "<tr><td class=\"l\" title=\"" << escape(task.id) << "\">" << escape(task.description) << "</td><td class=\"l\">"
      << escape(task.group) << "</td>";
    for (const auto& r : in.runs) {
      const SnapshotScore* s = r.evaluation.find(task.id, in.snapshots);
      h << "<td>" << (s ? fmt(s->rate()) : std::string("–")) << "</td>";
    }
    h << "</tr>";
  }
  h << "</table>";

  // Failure gallery
  h << "<h2>Failures and their diagnoses</h2>";
  int shown = 0;
  for (const auto& r : in.runs)
    for (const auto& x : r.training.records) {
      if (!x.diagnosis) continue;
      ++shown;
      h << "<div class=\"failure\"><b>" << escape(r.strategy) << "</b> · " << escape(x.task) << " · iteration "
        << x.iteration << " · " << escape(to_string(x.diagnosis->kind));
      if (x.diagnosis->chunk_index >= 0) h << " in chunk " << x.diagnosis->chunk_index + 1;
      h << "<p>" << escape(x.diagnosis->explanation) << "</p><div>";
      for (const auto& f : x.evidence)
        if (auto png = encode_png(f))
          h << "<img alt=\"evidence frame\" src=\"data:image/png;base64," << base64_encode(*png) << "\">";
      h << "</div></div>";
    }
  if (shown == 0) h << "<p>No diagnosed failures.</p>";
  h << "</body></html>\n";
  return h.str();
}

Result<void> write_report(const ReportInput& input, const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return make_error(ErrorCode::io_error, "cannot create '" + dir.string() + "': " + ec.message());
  for (const auto& [name, text] : {std::pair{"report.json", report_json(input, 1)}, std::pair{"report.html", report_html(input)}}) {
    // A reader (or a run killed mid-write) sees the old report or the new
    // one, never half of one: write a temporary file, then rename it over.
    const auto path = dir / name;
    const auto temporary = dir / (std::string(".") + name + ".tmp");
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    out << text;
    out.close();
    if (!out) {
      std::filesystem::remove(temporary, ec);
      return make_error(ErrorCode::io_error, "cannot write '" + temporary.string() + "'");
    }
    std::filesystem::rename(temporary, path, ec);
    if (ec) return make_error(ErrorCode::io_error, "cannot replace '" + path.string() + "': " + ec.message());
  }
  return ok();
}

}  // namespace vireskill::loop
