#include "loop/evidence_files.hpp"

#include <algorithm>
#include <fstream>
#include <iterator>
#include <vector>

#include "vireskill/core/encoding.hpp"
#include "vireskill/core/image.hpp"
#include "vireskill/core/log.hpp"

namespace vireskill::loop::detail {

namespace {
constexpr std::size_t kMostFramesPerRecord = 64;  // what load() looks for
}

std::filesystem::path EvidenceFiles::directory_of(const std::filesystem::path& journal) {
  return std::filesystem::path(journal.string() + ".evidence");
}

EvidenceFiles::EvidenceFiles(const std::filesystem::path& journal, std::size_t budget_bytes)
    : directory_(directory_of(journal)), budget_(budget_bytes) {
  std::error_code ec;
  for (auto it = std::filesystem::directory_iterator(directory_, ec); !ec && it != std::filesystem::directory_iterator();
       it.increment(ec))
    if (it->is_regular_file(ec)) used_ += static_cast<std::size_t>(it->file_size(ec));
}

std::filesystem::path EvidenceFiles::file_of(const IterationRecord& record, std::size_t index) const {
  // Task ids hold '/' and anything else: the file is named by their hash.
  const std::string_view task = record.task;
  const auto* bytes = reinterpret_cast<const std::uint8_t*>(task.data());
  return directory_ / (fnv1a64_hex({bytes, task.size()}) + "-" + std::to_string(record.iteration) + "-" +
                       std::to_string(index) + ".png");
}

Result<void> EvidenceFiles::save(IterationRecord& record) {
  if (record.evidence.empty()) return ok();
  std::lock_guard lock(mutex_);
  std::vector<Frame> kept;
  for (std::size_t i = 0; i < record.evidence.size(); ++i) {
    auto png = encode_png(record.evidence[i]);
    if (!png) continue;  // a malformed frame is no evidence
    const auto path = file_of(record, kept.size());
    // A rerun iteration (its journal line was lost) writes its files again:
    // what they held is not counted twice.
    std::error_code ec;
    std::size_t replaced = std::filesystem::is_regular_file(path, ec)
                               ? static_cast<std::size_t>(std::filesystem::file_size(path, ec))
                               : 0;
    if (ec) replaced = 0;
    if (used_ - std::min(used_, replaced) + png->size() > budget_) break;
    std::filesystem::create_directories(directory_, ec);
    const auto tmp = std::filesystem::path(path.string() + ".tmp");
    {
      std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
      out.write(reinterpret_cast<const char*>(png->data()), static_cast<std::streamsize>(png->size()));
      if (!out) return make_error(ErrorCode::io_error, "cannot write the evidence frame '" + tmp.string() + "'");
    }
    std::filesystem::rename(tmp, path, ec);
    if (ec) return make_error(ErrorCode::io_error, "cannot write '" + path.string() + "': " + ec.message());
    used_ = used_ - std::min(used_, replaced) + png->size();
    kept.push_back(std::move(record.evidence[i]));
  }
  record.evidence = std::move(kept);
  return ok();
}

void EvidenceFiles::load(IterationRecord& record) const {
  record.evidence.clear();
  if (!record.diagnosis) return;
  for (std::size_t i = 0; i < kMostFramesPerRecord; ++i) {
    std::ifstream in(file_of(record, i), std::ios::binary);
    if (!in) return;
    const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    auto frame = decode_png(bytes);
    if (!frame) {
      // A damaged file loses that picture from the gallery, nothing else.
      log(LogLevel::warning, "loop.trainer", "evidence frame unreadable: " + frame.error().describe());
      return;
    }
    record.evidence.push_back(std::move(*frame));
  }
}

}  // namespace vireskill::loop::detail
