// progd inspect: a readable summary of a data set directory, a lanelet2 map, a challenge CSV, or an AV2
// scenario parquet / static map JSON.
#include <algorithm>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli/args.hpp"
#include "cli/command.hpp"
#include "dyngraph/forecast/av2.hpp"
#include "dyngraph/forecast/csv.hpp"
#include "dyngraph/forecast/interaction/challenge_csv.hpp"
#include "dyngraph/forecast/interaction/lanelet2_map.hpp"
#include "dyngraph/util/error.hpp"
#include "dyngraph/util/input_file.hpp"
#include "dyngraph/util/json_input.hpp"

namespace progd::cli::cmd_inspect {
namespace {

using namespace dyngraph;
using namespace dyngraph::forecast;
namespace fs = std::filesystem;

std::string mark_name(LaneMark m) {
  switch (m) {
    case LaneMark::Unknown: return "unknown";
    case LaneMark::None: return "none";
    case LaneMark::Virtual: return "virtual";
    case LaneMark::Dashed: return "dashed";
    case LaneMark::Solid: return "solid";
    case LaneMark::DoubleDashed: return "double_dashed";
    case LaneMark::DoubleSolid: return "double_solid";
    case LaneMark::DashedSolid: return "dashed_solid";
    case LaneMark::SolidDashed: return "solid_dashed";
    case LaneMark::RoadBorder: return "road_border";
    case LaneMark::StopLine: return "stop_line";
  }
  return "unknown";
}

std::string lane_type_name(LaneType t) {
  switch (t) {
    case LaneType::Vehicle: return "vehicle";
    case LaneType::Bike: return "bike";
    case LaneType::Bus: return "bus";
    case LaneType::Crosswalk: return "crosswalk";
    case LaneType::Unknown: return "unknown";
  }
  return "unknown";
}

std::string fixed(double v, int digits = 1) {
  std::ostringstream os;
  os << std::fixed << std::setprecision(digits) << v;
  return os.str();
}

template <class Map>
std::string histogram(const Map& counts) {
  std::string out;
  for (const auto& [name, n] : counts) out += (out.empty() ? "" : ", ") + name + " " + std::to_string(n);
  return out.empty() ? "none" : out;
}

double polyline_length(const Polyline& p) {
  double len = 0;
  for (Index i = 1; i < p.rows(); ++i) len += (p.row(i) - p.row(i - 1)).norm();
  return len;
}

/// What a summary adds to the totals of a directory.
struct Totals {
  Index files = 0, maps = 0, lanes = 0, cases = 0, agents = 0;
};

void print_map(std::ostream& os, const LaneMap& m, Totals& totals) {
  std::map<std::string, Index> types, marks;
  double total = 0, shortest = 0, longest = 0;
  Index successors = 0, neighbours = 0, changes = 0, intersection = 0;
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  for (const Lane& l : m.lanes) {
    ++types[lane_type_name(l.type)];
    ++marks[mark_name(l.left.mark)];
    ++marks[mark_name(l.right.mark)];
    const double len = polyline_length(l.centerline);
    shortest = total == 0 ? len : std::min(shortest, len);
    longest = std::max(longest, len);
    total += len;
    successors += static_cast<Index>(l.successors.size());
    neighbours += l.left_neighbor.has_value() + l.right_neighbor.has_value();
    changes += l.can_change_left + l.can_change_right;
    intersection += l.is_intersection;
    for (Index i = 0; i < l.centerline.rows(); ++i) {
      x0 = std::min(x0, l.centerline(i, 0));
      x1 = std::max(x1, l.centerline(i, 0));
      y0 = std::min(y0, l.centerline(i, 1));
      y1 = std::max(y1, l.centerline(i, 1));
    }
  }
  const auto n = static_cast<Index>(m.lanes.size());
  os << "  map " << m.name << ": " << n << " lanes (" << histogram(types) << "), " << m.crosswalks.size()
     << " crosswalks, " << m.drivable_areas.size() << " drivable areas\n";
  if (n > 0) {
    os << "  lane length: total " << fixed(total) << " m, min " << fixed(shortest) << ", mean "
       << fixed(total / static_cast<double>(n)) << ", max " << fixed(longest) << "\n";
    os << "  topology: " << successors << " successor links, " << neighbours << " neighbour links (" << changes
       << " with lane change allowed)";
    if (intersection > 0) os << ", " << intersection << " intersection lanes";
    os << "\n  bounds: " << histogram(marks) << "\n";
    os << "  extent: x " << fixed(x0) << " .. " << fixed(x1) << " m, y " << fixed(y0) << " .. " << fixed(y1) << " m\n";
  }
  ++totals.maps;
  totals.lanes += n;
}

void print_cases(std::ostream& os, const std::vector<Scenario>& cases, bool test, Totals& totals) {
  std::map<std::string, Index> types;
  std::map<std::string, Index> locations;
  Index agents = 0, fewest = 0, most = 0, complete = 0, egos = 0, targets = 0, valid = 0, slots = 0;
  for (const Scenario& sc : cases) {
    ++locations[sc.location];
    const auto n = static_cast<Index>(sc.agents.size());
    fewest = agents == 0 ? n : std::min(fewest, n);
    most = std::max(most, n);
    agents += n;
    const Index steps = test ? sc.split.observed_steps : sc.num_steps();
    for (const Agent& a : sc.agents) {
      ++types[std::string(to_string(a.type))];
      Index v = 0;
      for (Index t = 0; t < steps; ++t) v += a.is_valid(t);
      valid += v;
      slots += steps;
      complete += is_vehicle(a.type) && v == steps;
      egos += a.roles.is_ego;
      targets += a.roles.to_predict;
    }
  }
  const auto nc = static_cast<double>(std::max<std::size_t>(1, cases.size()));
  os << "  " << cases.size() << " cases, location " << histogram(locations) << "\n";
  if (!cases.empty()) {
    const TimeSplit& s = cases.front().split;
    os << "  agents: " << agents << " (" << histogram(types) << "), per case min " << fewest << ", mean "
       << fixed(static_cast<double>(agents) / nc) << ", max " << most << "\n";
    os << "  steps per case: " << (test ? s.observed_steps : s.total_steps()) << " at " << fixed(1.0 / s.dt, 0)
       << " Hz (" << s.observed_steps << " observed + " << s.future_steps << " future"
       << (test ? ", future not in the file" : "") << "), valid " << fixed(100.0 * static_cast<double>(valid) / static_cast<double>(std::max<Index>(1, slots)))
       << " % of agent-steps\n";
    os << "  fully observed vehicles per case: " << fixed(static_cast<double>(complete) / nc);
    if (egos > 0 || targets > 0)
      os << "; egos " << egos << ", targets per case " << fixed(static_cast<double>(targets) / nc);
    os << "\n";
  }
  totals.cases += static_cast<Index>(cases.size());
  totals.agents += agents;
}

std::vector<std::string> header_fields(const std::string& text) {
  std::vector<std::string> fields;
  std::string field;
  for (char ch : text.substr(0, text.find('\n'))) {
    if (ch == ',') {
      fields.push_back(field);
      field.clear();
    } else if (ch != '\r') {
      field += ch;
    }
  }
  fields.push_back(field);
  return fields;
}

/// INTERACTION submission files (`<Scenario>_sub.csv`) have x1, y1, psi_rad1, ... columns.
bool is_submission_header(const std::string& text) {
  const auto f = header_fields(text);
  return std::find(f.begin(), f.end(), "x1") != f.end() && std::find(f.begin(), f.end(), "y1") != f.end();
}

void print_submission(std::ostream& os, const fs::path& shown, const std::string& text) {
  const auto f = header_fields(text);
  Index modes = 0;
  while (std::find(f.begin(), f.end(), "x" + std::to_string(modes + 1)) != f.end()) ++modes;
  Index rows = 0;
  for (std::size_t i = text.find('\n'); i != std::string::npos && i + 1 < text.size(); i = text.find('\n', i + 1))
    ++rows;
  os << shown.string() << ": INTERACTION submission CSV\n  " << rows << " rows, " << modes << " modes\n";
}

/// Summarises one file; returns false for files it does not know.
bool inspect_file(std::ostream& os, const fs::path& path, const fs::path& shown, Totals& totals) {
  const std::string ext = path.extension().string();
  const std::string name = path.filename().string();
  if (ext == ".osm") {
    os << shown.string() << ": lanelet2 map\n";
    print_map(os, interaction::read_lanelet2_osm(path), totals);
  } else if (ext == ".csv") {
    const std::string text = read_text_file(path);
    if (is_submission_header(text)) {
      print_submission(os, shown, text);
    } else {
      const interaction::ChallengeCsv csv =
          interaction::parse_challenge_csv(text, path.string(), interaction::location_from_challenge_file_name(path));
      const bool test = csv.kind == interaction::ChallengeKind::Test;
      os << shown.string() << ": INTERACTION challenge CSV (" << (test ? "test, observed only" : "train/val") << ")\n";
      print_cases(os, csv.cases, test, totals);
    }
  } else if (ext == ".parquet") {
    os << shown.string() << ": Argoverse 2 scenario\n";
    const Scenario sc = av2::read_scenario(path);
    std::map<std::string, Index> categories;
    for (const Agent& a : sc.agents) {
      static const char* names[] = {"fragment", "unscored", "scored", "focal"};
      ++categories[names[static_cast<int>(a.roles.category)]];
    }
    os << "  scenario " << sc.id << "\n";
    print_cases(os, {sc}, false, totals);
    os << "  track categories: " << histogram(categories) << "\n";
  } else if (ext == ".json" && name.rfind("log_map_archive", 0) == 0) {
    os << shown.string() << ": Argoverse 2 static map\n";
    av2::MapStats stats;
    print_map(os, av2::read_map(path, &stats), totals);
    if (stats.dangling_references > 0)
      os << "  dangling references dropped: " << stats.dangling_references << "\n";
  } else if (name == "synthetic_manifest.json") {
    const auto j = parse_json_input(read_text_file(path), path.string());
    read_guarded(path.string(), [&] {
      os << shown.string() << ": synthetic data set manifest, seed " << j.value("seed", 0ull) << ", "
         << j.value("cases", 0ll) << " cases requested\n";
    });
  } else {
    return false;
  }
  ++totals.files;
  return true;
}

int run(const std::vector<std::string>& argv) {
  progd::cli::Args args("progd inspect PATH  (or: progd inspect --path PATH)",
                        "Prints a readable summary of PATH: a data set directory (every .osm, challenge .csv, AV2\n"
                        ".parquet and log_map_archive_*.json below it, then totals), a lanelet2 map (.osm), an\n"
                        "INTERACTION challenge CSV (or submission CSV), an Argoverse 2 scenario parquet or static map\n"
                        "JSON: counts, lane lengths and marks, agent types, steps, roles. In a directory, a file that\n"
                        "cannot be read is reported and skipped.");
  args.option("path", "file or directory to summarise").positional("path");
  if (!args.parse(argv)) return 0;
  const fs::path path = args.get("path");
  if (!fs::exists(path)) throw progd::cli::UsageError("no such file or directory: " + path.string());
  Totals totals;
  if (!fs::is_directory(path)) {
    if (!inspect_file(std::cout, path, path, totals))
      throw progd::cli::UsageError("cannot inspect " + path.string() +
                                   ": expected a directory, .osm, .csv, .parquet or log_map_archive_*.json");
    return 0;
  }
  std::vector<fs::path> files;
  for (const auto& e : fs::recursive_directory_iterator(path))
    if (e.is_regular_file()) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  Index unreadable = 0;
  for (const fs::path& f : files) {
    try {
      inspect_file(std::cout, f, fs::relative(f, path), totals);
    } catch (const dyngraph::Error& e) {  // one bad file does not hide the rest of the directory
      std::cout << fs::relative(f, path).string() << ": cannot read: " << e.what() << "\n";
      ++unreadable;
    }
  }
  if (unreadable > 0) std::cout << "unreadable: " << unreadable << " files\n";
  std::cout << "total: " << totals.files << " files, " << totals.maps << " maps (" << totals.lanes << " lanes), "
            << totals.cases << " cases, " << totals.agents << " agents\n";
  return 0;
}

const progd::cli::Registration reg{{"inspect", "summarise a data set directory, map, CSV or AV2 file", run}};

}  // namespace
}  // namespace progd::cli::cmd_inspect
