#pragma once
/// \file
/// The training log: one JSON object per line, appended and flushed line by line, so a killed run loses at
/// most the line being written. Every line has a "step" (the global step it describes). A resumed run first
/// keeps only the lines up to its checkpoint's step (dropping a torn last line too) and rewrites the file
/// atomically; the lines of the steps it repeats are then written again, so the log of a resumed run reads
/// like the log of an uninterrupted one. Single-threaded.

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "dyngraph/util/atomic_file.hpp"
#include "dyngraph/util/compiled_functions.hpp"
#include "dyngraph/util/error.hpp"

namespace dyngraph::train {

class JsonLinesLog {
public:
  /// A log that writes nothing.
  JsonLinesLog() = default;

  /// Opens `path` (parent directories created). keep_through_step: keep the existing lines whose "step" is
  /// at most this value and drop the rest; nullopt: start an empty log. Throws dyngraph::Error on I/O failure.
  JsonLinesLog(const std::filesystem::path& path, std::optional<std::int64_t> keep_through_step);

  bool enabled() const { return out_.is_open(); }
  const std::filesystem::path& path() const noexcept { return path_; }

  /// Appends `entry` as one line and flushes.
  void write(const nlohmann::json& entry) {
    if (!out_.is_open()) return;
    out_ << entry.dump() << '\n' << std::flush;
    if (!out_) throw Error("writing training log " + path_.string() + " failed");
  }

private:
  std::filesystem::path path_;
  std::ofstream out_;
};

#if DYNGRAPH_FUNCTION_BODIES
DYNGRAPH_DECL JsonLinesLog::JsonLinesLog(const std::filesystem::path& path, std::optional<std::int64_t> keep_through_step)
    : path_(path) {
  std::string kept;
  if (keep_through_step) {
    std::ifstream in(path);
    std::string line;
    while (std::getline(in, line)) {
      if (in.eof()) break;  // no newline: a torn last line
      const nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
      if (j.is_object() && j.contains("step") && j["step"].is_number_integer() &&
          j["step"].get<std::int64_t>() <= *keep_through_step)
        kept += line + "\n";
    }
  }
  write_file_atomically(path, kept);
  out_.open(path, std::ios::app);
  if (!out_) throw Error("cannot open training log " + path.string() + " for appending");
}
#endif

}  // namespace dyngraph::train
