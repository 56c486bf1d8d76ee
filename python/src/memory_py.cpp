// The skill stores (SQLite, PostgreSQL) and the retriever (formula R).
#include <pybind11/stl.h>

#include <fstream>

#include "python/src/bindings.hpp"
#include "vireskill/memory/retriever.hpp"
#include "vireskill/memory/skill_io.hpp"
#include "vireskill/memory/postgres_skill_store.hpp"
#include "vireskill/memory/skill_memory.hpp"
#include "vireskill/memory/sqlite_skill_store.hpp"

namespace vireskill::python {

void define_memory(py::module_& m) {
  py::class_<ExportReport>(m, "ExportReport", "What export_jsonl wrote.")
      .def_readonly("tasks", &ExportReport::tasks, "Tasks with at least one record written.")
      .def_readonly("records", &ExportReport::records, "Records (lines) written.")
      .def_property_readonly(
          "problems",
          [](const ExportReport& r) {
            py::list out;
            for (const auto& p : r.problems) out.append(py::make_tuple(p.task, p.iteration, p.error.describe()));
            return out;
          },
          "[(task, iteration, message)]: records that could not be read (partial mode; iteration 0 = the\n"
          "task's history).")
      .def("__repr__", [](const ExportReport& r) {
        return "ExportReport(tasks=" + std::to_string(r.tasks) + ", records=" + std::to_string(r.records) +
               ", problems=" + std::to_string(r.problems.size()) + ")";
      });
  py::class_<ImportReport>(m, "ImportReport", "What import_jsonl stored.")
      .def_readonly("records", &ImportReport::records, "Records stored.")
      .def_readonly("skipped", &ImportReport::skipped, "Records filtered out.")
      .def_property_readonly(
          "problems",
          [](const ImportReport& r) {
            py::list out;
            for (const auto& p : r.problems) out.append(py::make_tuple(p.line, p.error.describe()));
            return out;
          },
          "[(line, message)]: lines that could not be imported (partial mode; 1-based).")
      .def("__repr__", [](const ImportReport& r) {
        return "ImportReport(records=" + std::to_string(r.records) + ", skipped=" + std::to_string(r.skipped) +
               ", problems=" + std::to_string(r.problems.size()) + ")";
      });

  // The durable stores share SkillMemory: JSON lines, task records, metadata.
  py::class_<SkillMemory, SkillStore, std::shared_ptr<SkillMemory>>(
      m, "SkillMemory", "A durable skill store (SQLite or PostgreSQL). Thread-safe.")
      .def_property_readonly("location", &SkillMemory::location, "Where it lives (a path, or a URL without password).")
      .def_property_readonly("schema_version", &SkillMemory::schema_version,
                             "The schema version of the open store (an int).")
      .def("changes_since",
           [](SkillMemory& s, std::uint64_t after) {
             auto c = unwrap(without_gil([&] { return s.changes_since(after); }));
             return py::make_tuple(c.sequence, c.tasks);
           },
           py::arg("after") = 0, "(sequence, tasks put since `after`): the store's change sequence.")
      .def("set_metadata", [](SkillMemory& s, const std::string& k, const std::string& v) { unwrap(s.set_metadata(k, v)); },
           "Records run metadata: the value (second argument, str) under the key (first argument, str; e.g. 'model',\n"
           "'suite', 'trainer.seed'). InvalidArgumentError for an empty key; UnsupportedError on a read-only store.")
      .def("metadata", [](SkillMemory& s, const std::string& k) { return unwrap(s.metadata(k)); },
           "The metadata value (str) recorded under the key (the argument, str), or None when it is unset.")
      .def("export_jsonl",
           [](SkillMemory& s, const std::string& path, bool latest_only, bool partial) {
             std::ofstream out(path, std::ios::binary | std::ios::trunc);
             if (!out) raise(Error{ErrorCode::io_error, "cannot write '" + path + "'"});
             ExportOptions o;
             o.scope = latest_only ? ExportOptions::Scope::latest : ExportOptions::Scope::history;
             o.partial = partial;
             return unwrap(without_gil([&] { return export_skills(s, out, o); }));
           },
           py::arg("path"), py::arg("latest_only") = false, py::arg("partial") = false,
           "Writes JSON lines (docs/memory.md \"Export / import\"): every version, or each task's latest with\n"
           "latest_only. A record that cannot be read fails the export unless partial, which writes the\n"
           "readable ones and lists the rest in the report's `problems`. Returns an ExportReport.")
      .def("import_jsonl",
           [](SkillMemory& s, const std::string& path, bool partial) {
             std::ifstream in(path, std::ios::binary);
             if (!in) raise(Error{ErrorCode::not_found, "cannot read '" + path + "'"});
             ImportOptions o;
             o.partial = partial;
             return unwrap(without_gil([&] { return import_skills(s, in, o); }));
           },
           py::arg("path"), py::arg("partial") = false,
           "Reads JSON lines: all or nothing (the first bad line is the error, nothing stored) unless\n"
           "partial, which stores the good lines and lists the bad ones in the report's `problems`.\n"
           "Returns an ImportReport.");


  py::class_<SqliteSkillStore, SkillMemory, std::shared_ptr<SqliteSkillStore>>(
      m, "SqliteSkillStore", "The skill memory in one SQLite file (or ':memory:'). Thread-safe.")
      .def(py::init([](const std::string& path, bool create_if_missing, bool read_only, int busy_timeout_ms) {
             SqliteStoreOptions o;
             o.path = path;
             o.create_if_missing = create_if_missing;
             o.read_only = read_only;
             o.busy_timeout_ms = busy_timeout_ms;
             return std::shared_ptr<SqliteSkillStore>(unwrap(SqliteSkillStore::open(o)));
           }),
           py::arg("path"), py::arg("create_if_missing") = true, py::arg("read_only") = false,
           py::arg("busy_timeout_ms") = 10000);

  py::class_<PostgresSkillStore, SkillMemory, std::shared_ptr<PostgresSkillStore>>(
      m, "PostgresSkillStore",
      "The skill memory in a PostgreSQL schema, shared by many robots and trainers (docs/memory.md). Thread-safe.")
      .def(py::init([](const std::string& connection, const std::string& schema, bool create_if_missing,
                       bool read_only, int reconnect_timeout_ms) {
             PostgresStoreOptions o;
             o.connection = connection;
             o.schema = schema;
             o.create_if_missing = create_if_missing;
             o.read_only = read_only;
             o.reconnect_timeout_ms = reconnect_timeout_ms;
             return std::shared_ptr<PostgresSkillStore>(
                 unwrap(without_gil([&] { return PostgresSkillStore::open(o); })));
           }),
           py::arg("connection") = "", py::arg("schema") = "vireskill", py::arg("create_if_missing") = true,
           py::arg("read_only") = false, py::arg("reconnect_timeout_ms") = 30000)
      .def_property_readonly("schema", &PostgresSkillStore::schema,
                             "The PostgreSQL schema that holds the store (default 'vireskill').");

  m.def(
      "open_store",
      [](const std::string& locator, bool create_if_missing, bool read_only) {
        return std::shared_ptr<SkillMemory>(unwrap(without_gil([&] {
          return open_skill_memory(locator, {.create_if_missing = create_if_missing, .read_only = read_only});
        })));
      },
      py::arg("locator"), py::arg("create_if_missing") = true, py::arg("read_only") = false,
      "Opens a store by locator: a SQLite path, 'sqlite:PATH', or 'postgresql://...[?schema=NAME]'.");

  py::class_<RetrievalHit>(m, "RetrievalHit", "A retrieved skill, the rule that chose it and its scores.")
      .def_property_readonly("skill", [](const RetrievalHit& h) { return *h.skill; }, "The retrieved Skill (a copy).")
      .def_property_readonly("rule", [](const RetrievalHit& h) {
        return h.rule == RetrievalRule::task_similarity ? "task_similarity" : "line_similarity";
      }, "The rule that selected it: 'task_similarity' or 'line_similarity'.")
      .def_readonly("score", &RetrievalHit::score,
                    "Its score under rule: task_score or line_score, a cosine in [-1, 1].")
      .def_readonly("task_score", &RetrievalHit::task_score,
                    "The cosine of the task descriptions' embeddings, in [-1, 1] (computed for every hit).")
      .def_readonly("line_score", &RetrievalHit::line_score,
                    "The mean over the failed plan's lines of the best line cosine, in [-1, 1] (0 without a failed "
                    "plan).")
      .def("__repr__", [](const RetrievalHit& h) {
        return "RetrievalHit(" + h.skill->task_id + ", score=" + std::to_string(h.score) + ")";
      });

  // The retriever borrows its store and embedder: keep_alive ties their
  // Python objects to it.
  py::class_<Retriever, std::shared_ptr<Retriever>>(m, "Retriever",
                                                   "Formula (R) over a store's skills. One thread at a time.")
      .def(py::init([](SkillStore& store, Embedder& embedder) {
             return std::shared_ptr<Retriever>(unwrap(without_gil([&] { return Retriever::create(store, embedder); })));
           }),
           py::arg("store"), py::arg("embedder"), py::keep_alive<1, 2>(), py::keep_alive<1, 3>())
      .def(
          "retrieve",
          [](Retriever& r, const std::string& description, std::optional<Plan> failed_plan, int k, const std::string& task_id,
             double task_threshold, bool exclude_current_task, bool skill_transfer) {
            RetrievalQuery q;
            q.task_description = description;
            if (failed_plan) q.failed_plan = *failed_plan;
            q.k = k;
            q.task_id = task_id;
            q.task_threshold = task_threshold;
            q.exclude_current_task = exclude_current_task;
            q.skill_transfer = skill_transfer;
                        return unwrap(without_gil([&] { return r.retrieve(q); }));
          },
          py::arg("task_description"), py::arg("failed_plan") = std::nullopt, py::arg("k") = 4, py::arg("task_id") = "",
          py::arg("task_threshold") = 0.5, py::arg("exclude_current_task") = false, py::arg("skill_transfer") = true,
          "Formula (R): up to ceil(k/2) skills by task-description cosine (those >= task_threshold, in [-1, 1]) and\n"
          "floor(k/2) by similarity to failed_plan's lines, deduplicated by task; k in 0..1000. task_id is the task\n"
          "being planned: exclude_current_task drops its own skill, skill_transfer=False drops every other task's.\n"
          "Returns a list of RetrievalHit. InvalidArgumentError for k or task_threshold out of range.")
      .def("refresh", [](Retriever& r, std::optional<std::string> task) {
        unwrap(without_gil([&] { return task ? r.refresh_task(*task) : r.refresh(); }));
      }, py::arg("task_id") = std::nullopt,
         "Brings the index up to date with the store (it does not follow it by itself): one task's versions with\n"
         "task_id (e.g. right after a put), else the whole index. Raises the store's and embedder's errors.")
      .def("__len__", &Retriever::size);
}

}  // namespace vireskill::python
