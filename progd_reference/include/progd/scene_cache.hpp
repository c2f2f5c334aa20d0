#pragma once
/// \file
/// The on-disk cache of a training data set's preprocessing: every case as model inputs (forecast::SceneInputs:
/// scene frame, lane graph, DFS candidates, ground truth) plus its ground-truth tracks without the map (all the
/// metrics read), and the messages of the data files that were skipped. One binary file per (data, settings):
///
///   "PROGD-SCENES-1\n", u64 key, u64 payload bytes, payload, u64 FNV-1a 64 of the payload   (little endian)
///
/// The key is FNV-1a 64 over the cache layout version, the data format, the settings that change the inputs
/// (T_o, T_f, the DFS candidate options) and, for every data file below the data folder (*.csv, *.osm,
/// *.parquet, *.json, in path order), its relative path, size and the FNV-1a 64 of its bytes: a changed,
/// added or removed file or setting gives another key, hence another cache file. A file whose header, length
/// or checksum does not match is reported as corrupt (read_scene_cache throws InputError naming it) and the
/// caller rebuilds it. Written with write_file_atomically. Pure functions (thread-safe on distinct files).

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "dyngraph/forecast/csv.hpp"
#include "dyngraph/forecast/dataset_loader.hpp"
#include "dyngraph/forecast/scene_inputs.hpp"
#include "dyngraph/util/atomic_file.hpp"
#include "dyngraph/util/error.hpp"
#include "progd/compiled_functions.hpp"
#include "progd/config.hpp"

namespace progd {

/// The preprocessed cases of one data set (the cache's contents).
struct PreprocessedData {
  std::vector<dyngraph::forecast::Scenario> ground_truth;     ///< per case: tracks and roles, no map
  std::vector<dyngraph::forecast::SceneInputs> scenes;        ///< per case: the model inputs
  std::vector<std::string> skipped;                           ///< messages of the data files left out
};

namespace detail {

inline constexpr std::string_view kSceneCacheMagic = "PROGD-SCENES-1\n";

inline std::uint64_t fnv1a(std::string_view bytes, std::uint64_t h = 1469598103934665603ull) {
  for (const unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

/// Eigen matrices and arrays (written as rows, cols, then the entries row by row).
template <class T>
concept EigenObject = requires { T::RowsAtCompileTime; };

/// Appends plain values, vectors and Eigen matrices as raw little-endian bytes.
class ByteWriter {
public:
  template <class T>
    requires std::is_trivially_copyable_v<T>
  void put(const T& v) {
    out_.append(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  void put(const std::string& s) {
    put<std::uint64_t>(s.size());
    out_ += s;
  }
  template <class T>
  void put(const std::vector<T>& v) {
    put<std::uint64_t>(v.size());
    if constexpr (std::is_trivially_copyable_v<T>)
      out_.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
    else
      for (const T& x : v) put(x);
  }
  template <class Derived>
  void put_matrix(const Eigen::DenseBase<Derived>& m) {
    put<std::int64_t>(m.rows());
    put<std::int64_t>(m.cols());
    for (Index r = 0; r < m.rows(); ++r)
      for (Index c = 0; c < m.cols(); ++c) put(m(r, c));
  }
  template <class T>
  void field(const T& v) {
    if constexpr (EigenObject<T>)
      put_matrix(v);
    else
      put(v);
  }
  template <class T>
  void resize(const std::vector<T>& v) {
    put<std::uint64_t>(v.size());
  }
  std::string& bytes() { return out_; }

private:
  std::string out_;
};

/// Reads what ByteWriter wrote; any overrun throws InputError naming the file and the byte offset.
class ByteReader {
public:
  ByteReader(std::string_view bytes, std::string file, std::uint64_t base) : in_(bytes), file_(std::move(file)), base_(base) {}
  template <class T>
    requires std::is_trivially_copyable_v<T>
  T get() {
    T v;
    std::memcpy(&v, take(sizeof(T)), sizeof(T));
    return v;
  }
  /// A length prefix, checked against the bytes left at `min_bytes` per element.
  std::size_t length(std::size_t min_bytes) {
    const auto n = get<std::uint64_t>();
    if (n > left() / std::max<std::size_t>(min_bytes, 1)) fail("a length exceeds the file");
    return static_cast<std::size_t>(n);
  }
  void get(std::string& s) {
    const auto n = length(1);
    s.assign(take(n), n);
  }
  template <class T>
  void get(std::vector<T>& v) {
    const auto n = length(std::is_trivially_copyable_v<T> ? sizeof(T) : sizeof(std::uint64_t));
    v.resize(n);
    if constexpr (std::is_trivially_copyable_v<T>) {
      const char* bytes = take(n * sizeof(T));
      if (n > 0) std::memcpy(v.data(), bytes, n * sizeof(T));  // an empty vector's data() may be null
    } else
      for (T& x : v) get(x);
  }
  template <class Derived>
  void get_matrix(Eigen::PlainObjectBase<Derived>& m) {
    using M = Eigen::PlainObjectBase<Derived>;
    const auto rows = get<std::int64_t>(), cols = get<std::int64_t>();
    if (rows < 0 || cols < 0 || (rows > 0 && static_cast<std::uint64_t>(cols) > left() / static_cast<std::uint64_t>(rows)))
      fail("matrix shape out of range");
    m.resize(rows, cols);
    for (Index r = 0; r < rows; ++r)
      for (Index c = 0; c < cols; ++c) m(r, c) = get<typename M::Scalar>();
  }
  template <class T>
  void field(T& v) {
    if constexpr (EigenObject<T>)
      get_matrix(v);
    else if constexpr (std::is_trivially_copyable_v<T>)
      v = get<T>();
    else
      get(v);
  }
  template <class T>
  void resize(std::vector<T>& v) {
    v.resize(length(sizeof(std::uint64_t)));
  }
  bool done() const { return pos_ == in_.size(); }
  [[noreturn]] void fail(const std::string& what) const {
    throw dyngraph::InputError(file_, dyngraph::InputError::Location::at_byte(base_ + pos_), "scene cache", what);
  }

private:
  std::uint64_t left() const { return in_.size() - pos_; }
  const char* take(std::size_t n) {
    if (n > left()) fail("truncated");
    const char* p = in_.data() + pos_;
    pos_ += n;
    return p;
  }
  std::string_view in_;
  std::string file_;
  std::uint64_t base_;
  std::size_t pos_ = 0;
};

/// The fields of a cached case, in file order, for both directions: `io` is a ByteWriter (const objects) or a
/// ByteReader (objects to fill); one list, so the writer and the reader cannot drift apart.
template <class IO, class Split>
void split_fields(IO& io, Split& s) {
  io.field(s.observed_steps);
  io.field(s.future_steps);
  io.field(s.dt);
}

template <class IO, class Scenario>
void ground_truth_fields(IO& io, Scenario& s) {
  io.field(s.id);
  io.field(s.location);
  split_fields(io, s.split);
  io.field(s.first_frame);
  io.field(s.first_timestamp_s);
  io.resize(s.agents);
  for (auto& a : s.agents) {
    io.field(a.id);
    io.field(a.type);
    io.field(a.roles);
    io.field(a.states);
    io.field(a.valid);
  }
}

template <class IO, class Scene>
void scene_fields(IO& io, Scene& s) {
  io.field(s.scenario_id);
  io.field(s.frame.origin);
  io.field(s.frame.theta);
  split_fields(io, s.split);
  io.field(s.agents);
  io.field(s.targets);
  io.field(s.types);
  io.field(s.history);
  io.field(s.history_padding);
  io.field(s.present);
  io.field(s.heading);
  io.field(s.speed);
  auto& g = s.lanes;
  io.field(g.centers);
  io.field(g.directions);
  io.field(g.lengths);
  io.field(g.types);
  io.field(g.in_intersection);
  io.field(g.can_change_left);
  io.field(g.can_change_right);
  io.field(g.lane_of);
  io.field(g.lane_offsets);
  io.field(g.lane_ids);
  for (auto& e : g.edges) {
    io.field(e.src);
    io.field(e.dst);
  }
  for (auto& e : g.lane_edges) {
    io.field(e.src);
    io.field(e.dst);
  }
  io.field(s.lane_features);
  io.field(s.candidates.offsets);
  io.field(s.candidates.indices);
  io.field(s.future);
  io.field(s.future_valid);
}

}  // namespace detail

/// The cache key of the data at `data` read as `format` into inputs for `config` (see the file comment).
PROGD_DECL std::uint64_t scene_cache_key(const std::filesystem::path& data, dyngraph::forecast::DatasetFormat format,
                                         const Config& config)
#if PROGD_FUNCTION_BODIES
{
  namespace fs = std::filesystem;
  std::string settings = "layout 1; format " + std::to_string(static_cast<int>(format)) + "; T_o " +
                         std::to_string(config.observed_steps) + "; T_f " + std::to_string(config.future_steps) +
                         "; candidates " + to_json(config)["candidates"].dump();
  std::uint64_t h = detail::fnv1a(settings);
  std::vector<fs::path> files;
  std::error_code ec;
  if (fs::is_regular_file(data, ec)) {
    files.push_back(data);
  } else if (fs::is_directory(data, ec)) {
    for (const fs::directory_entry& e : fs::recursive_directory_iterator(data)) {
      const std::string ext = e.path().extension().string();
      if (e.is_regular_file() && (ext == ".csv" || ext == ".osm" || ext == ".parquet" || ext == ".json"))
        files.push_back(e.path());
    }
  }
  std::sort(files.begin(), files.end());
  for (const fs::path& f : files) {
    const std::string bytes = dyngraph::forecast::read_text_file(f);
    h = detail::fnv1a(fs::relative(f, data, ec).generic_string() + "\n" + std::to_string(bytes.size()) + "\n", h);
    const std::uint64_t content = detail::fnv1a(bytes);
    h = detail::fnv1a(std::string_view(reinterpret_cast<const char*>(&content), sizeof content), h);
  }
  return h;
}
#else
;
#endif

/// Writes `data` as the cache file `file` with `key`, atomically.
PROGD_DECL void write_scene_cache(const std::filesystem::path& file, std::uint64_t key, const PreprocessedData& data)
#if PROGD_FUNCTION_BODIES
{
  detail::ByteWriter payload;
  payload.put(data.skipped);
  payload.put<std::uint64_t>(data.scenes.size());
  for (std::size_t i = 0; i < data.scenes.size(); ++i) {
    detail::ground_truth_fields(payload, data.ground_truth[i]);
    detail::scene_fields(payload, data.scenes[i]);
  }
  detail::ByteWriter out;
  out.bytes() = std::string(detail::kSceneCacheMagic);
  out.put(key);
  out.put<std::uint64_t>(payload.bytes().size());
  out.bytes() += payload.bytes();
  out.put(detail::fnv1a(payload.bytes()));
  dyngraph::write_file_atomically(file, out.bytes());
}
#else
;
#endif

/// Reads the cache file `file`, which must hold `key`. Throws InputError naming the file (and the byte) when it
/// is not a complete cache file of that key.
PROGD_DECL PreprocessedData read_scene_cache(const std::filesystem::path& file, std::uint64_t key)
#if PROGD_FUNCTION_BODIES
{
  const std::string bytes = dyngraph::forecast::read_text_file(file);
  const std::size_t head = detail::kSceneCacheMagic.size() + 2 * sizeof(std::uint64_t);
  auto fail = [&](const std::string& what) {
    throw dyngraph::InputError(file.string(), dyngraph::InputError::Location::none(), "scene cache", what);
  };
  if (bytes.size() < head + sizeof(std::uint64_t) || bytes.compare(0, detail::kSceneCacheMagic.size(), detail::kSceneCacheMagic) != 0)
    fail("not a ProgD scene cache file (bad header)");
  detail::ByteReader header(std::string_view(bytes).substr(detail::kSceneCacheMagic.size(), 16), file.string(),
                            detail::kSceneCacheMagic.size());
  if (header.get<std::uint64_t>() != key) fail("written for other data or settings (key mismatch)");
  const auto size = header.get<std::uint64_t>();
  if (size != bytes.size() - head - sizeof(std::uint64_t)) fail("truncated or padded (payload length mismatch)");
  const std::string_view payload = std::string_view(bytes).substr(head, size);
  std::uint64_t checksum = 0;
  std::memcpy(&checksum, bytes.data() + head + size, sizeof checksum);
  if (checksum != detail::fnv1a(payload)) fail("checksum mismatch (the file is damaged)");
  detail::ByteReader r(payload, file.string(), head);
  PreprocessedData data;
  r.get(data.skipped);
  const auto n = r.get<std::uint64_t>();
  for (std::uint64_t i = 0; i < n; ++i) {
    detail::ground_truth_fields(r, data.ground_truth.emplace_back());
    detail::scene_fields(r, data.scenes.emplace_back());
  }
  if (!r.done()) r.fail("trailing bytes after the last case");
  return data;
}
#else
;
#endif

}  // namespace progd
