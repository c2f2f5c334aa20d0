#pragma once
// The option parser of the progd subcommands, on CLI11: each command declares its options on an Args, then
// parse() reads them (CLI11 does the tokenising, `--name=VALUE`, required options, validation and the options
// file) and get*() return the values. Every value is checked while parsing, so a command refuses a bad option
// before it writes anything. Errors are UsageError and name the option; main.cpp turns them into exit status 2.
//
//  - option(name, help, default): `--name VALUE`, a string; required without a default. A given value must not
//    be empty unless the default is the empty string (which then means "not given").
//  - integer / unsigned_integer / number(name, help, range, default): typed, the value parsed and checked
//    against the inclusive range while parsing (an overflow is out of range).
//  - choice(name, help, choices, default): one of a fixed set of words.
//  - list(name, help): `--name A,B` or repeated `--name A --name B`, in order, empty pieces dropped.
//  - flag(name, help): a boolean `--name`.
//  - positional(name): the declared option `name` may also be given as the first bare argument.
// `--name VALUE`, `--name=VALUE` and `--name=` (an empty value) all work.
// Every command also takes `--options-file FILE`: option values read from a TOML/INI file (`name = value` per
// line, lists as `name = ["a", "b"]`); the command line wins over the file. `--help` / `-h` prints the help.
// Not thread-safe; an Args is parsed once.
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <functional>
#include <iterator>
#include <cstdint>
#include <iostream>
#include <limits>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <system_error>
#include <type_traits>
#include <vector>

#include <CLI/CLI.hpp>

namespace progd::cli {

class UsageError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

/// Inclusive bounds of a typed option.
template <class T>
struct Range {
  T min = std::numeric_limits<T>::lowest();
  T max = std::numeric_limits<T>::max();
};

class Args {
public:
  Args(std::string usage_line, std::string description)
      : usage_(std::move(usage_line)), description_(std::move(description)) {}

  /// Declares `--name VALUE`. Without a default the option is required.
  Args& option(const std::string& name, const std::string& help, std::optional<std::string> default_value = {}) {
    return add(Spec(name, help, Kind::text, "VALUE", std::move(default_value)));
  }
  /// Declares a signed integer `--name N` within `range`.
  Args& integer(const std::string& name, const std::string& help, Range<long long> range,
                std::optional<long long> default_value = {}) {
    return typed(name, help, Kind::integer, "N", "an integer", range, default_value);
  }
  /// Declares an unsigned 64-bit integer `--name N` within `range` (seeds).
  Args& unsigned_integer(const std::string& name, const std::string& help, Range<std::uint64_t> range = {},
                         std::optional<std::uint64_t> default_value = {}) {
    return typed(name, help, Kind::unsigned_integer, "N", "an unsigned integer", range, default_value);
  }
  /// Declares a finite number `--name X` within `range`.
  Args& number(const std::string& name, const std::string& help, Range<double> range,
               std::optional<double> default_value = {}) {
    return typed(name, help, Kind::number, "X", "a number", range, default_value);
  }
  /// Declares `--name WORD` with WORD one of `choices`.
  Args& choice(const std::string& name, const std::string& help, std::vector<std::string> choices,
               std::optional<std::string> default_value = {}) {
    std::string joined;
    for (std::size_t i = 0; i < choices.size(); ++i) joined += (i == 0 ? "" : "|") + choices[i];
    Spec s(name, help, Kind::text, joined, std::move(default_value));
    s.check = [choices, joined](const std::string& v) -> std::string {
      if (std::find(choices.begin(), choices.end(), v) != choices.end()) return "";
      return "unknown value '" + v + "', expected one of " + joined;
    };
    return add(std::move(s));
  }
  /// Declares `--name VALUE` that may be given several times (or with comma-separated values).
  Args& list(const std::string& name, const std::string& help) {
    return add(Spec(name, help, Kind::list, "A,B,...", std::nullopt));
  }
  /// Declares a boolean `--name`.
  Args& flag(const std::string& name, const std::string& help) {
    return add(Spec(name, help, Kind::flag, "", std::nullopt));
  }
  /// Lets the declared option `name` also be given as the first bare argument (`progd inspect PATH`).
  Args& positional(const std::string& name) {
    spec(name).positional = true;
    return *this;
  }

  /// Parses; returns false when --help was given (help already printed). Throws UsageError otherwise.
  bool parse(const std::vector<std::string>& argv) {
    CLI::App app(description_, usage_);
    app.set_help_flag("-h,--help", "show this help");
    app.set_config("--options-file", "", "read options from this TOML/INI file (`name = value` lines)");
    for (const Spec& s : specs_) declare(app, s);
    std::vector<std::string> reversed;  // CLI11 consumes from the back
    for (auto it = argv.rbegin(); it != argv.rend(); ++it) {
      if (it->size() > 3 && it->rfind("--", 0) == 0 && it->find('=') == it->size() - 1) {  // `--name=`: empty value
        reversed.emplace_back();
        reversed.push_back(it->substr(0, it->size() - 1));
      } else {
        reversed.push_back(*it);
      }
    }
    try {
      app.parse(reversed);
    } catch (const CLI::CallForHelp&) {
      print_help(std::cout);
      return false;
    } catch (const CLI::ParseError& e) {
      throw UsageError(e.what());
    }
    for (const Spec& s : specs_)
      if (app.get_option("--" + s.name)->count() > 0) given_.push_back(s.name);
    return true;
  }

  /// The value of an option (as given, else its default). Throws std::logic_error for an undeclared option or
  /// one without a default that was not given.
  std::string get(const std::string& name) const {
    if (auto it = values_.find(name); it != values_.end() && has(name)) return it->second;
    const Spec& s = spec(name);
    if (s.default_value) return *s.default_value;
    throw std::logic_error("option --" + name + " was not declared with a default");
  }
  /// True if the option was given (on the command line or in the options file).
  bool has(const std::string& name) const { return std::find(given_.begin(), given_.end(), name) != given_.end(); }
  bool flag_set(const std::string& name) const { return has(name); }
  std::vector<std::string> get_list(const std::string& name) const {
    std::vector<std::string> out;
    if (auto it = lists_.find(name); it != lists_.end())
      std::copy_if(it->second.begin(), it->second.end(), std::back_inserter(out), [](const std::string& v) { return !v.empty(); });
    return out;
  }
  long long get_int(const std::string& name) const { return converted<long long>(name, "an integer"); }
  std::uint64_t get_unsigned(const std::string& name) const { return converted<std::uint64_t>(name, "an unsigned integer"); }
  double get_double(const std::string& name) const { return converted<double>(name, "a number"); }

  /// The usage line, the description, and one aligned row per option.
  void print_help(std::ostream& os) const {
    std::vector<std::pair<std::string, std::string>> rows;
    for (const Spec& s : specs_) {
      std::string left = "--" + s.name + (s.hint.empty() ? "" : " " + s.hint);
      if (s.positional) left = upper(s.name) + ", " + left;
      std::string right = s.help;
      if (!s.bounds.empty()) right += ", in " + s.bounds;
      if (s.default_value && !s.default_value->empty()) right += " (default: " + *s.default_value + ")";
      if (s.kind == Kind::list) right += " (repeatable, comma-separated)";
      if (required(s)) right += " (required)";
      rows.emplace_back(std::move(left), std::move(right));
    }
    rows.emplace_back("--options-file FILE", "read options from a TOML/INI file (`name = value` lines; the command line wins)");
    rows.emplace_back("-h, --help", "show this help");
    os << "usage: " << usage_ << "\n\n" << description_ << "\n\noptions:\n";
    print_rows(os, rows);
  }

  /// Prints `rows` as two columns, the second aligned after the longest first one and wrapped at 110 columns.
  static void print_rows(std::ostream& os, const std::vector<std::pair<std::string, std::string>>& rows) {
    std::size_t width = 0;
    for (const auto& r : rows) width = std::max(width, r.first.size());
    const std::size_t indent = width + 4, wrap = std::max<std::size_t>(indent + 40, 110);
    for (const auto& [left, right] : rows) {
      std::string line = "  " + left + std::string(width - left.size() + 2, ' ');
      std::size_t start = 0;
      while (start < right.size()) {
        std::size_t take = right.size() - start;
        if (line.size() + take > wrap) {
          const std::size_t space = right.rfind(' ', start + (wrap - line.size()));
          if (space != std::string::npos && space > start) take = space - start;
        }
        os << line << right.substr(start, take) << "\n";
        start += take;
        while (start < right.size() && right[start] == ' ') ++start;
        line.assign(indent, ' ');
      }
    }
  }

private:
  enum class Kind { text, integer, unsigned_integer, number, list, flag };
  struct Spec {
    Spec(std::string name_, std::string help_, Kind kind_, std::string hint_, std::optional<std::string> default_)
        : name(std::move(name_)), help(std::move(help_)), kind(kind_), hint(std::move(hint_)),
          default_value(std::move(default_)) {}
    std::string name, help;
    Kind kind;
    std::string hint;  // the value's placeholder in the help ("N", "a|b", ...)
    std::optional<std::string> default_value;
    std::string bounds;                                  // "[min, max]" of typed options
    std::function<std::string(const std::string&)> check;  // "" if the value is acceptable, else the problem
    bool positional = false;
  };

  static std::string upper(std::string v) {
    for (char& c : v) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    return v;
  }
  static bool required(const Spec& s) { return s.kind != Kind::flag && s.kind != Kind::list && !s.default_value; }

  Args& add(Spec s) {
    if (std::any_of(specs_.begin(), specs_.end(), [&](const Spec& o) { return o.name == s.name; }))
      throw std::logic_error("option --" + s.name + " declared twice");
    if (s.kind == Kind::text && !(s.default_value && s.default_value->empty())) {
      // An empty value is refused unless "" is the default (the option's way of saying "none").
      auto inner = std::move(s.check);
      s.check = [inner](const std::string& v) -> std::string {
        if (v.empty()) return "needs a non-empty value";
        return inner ? inner(v) : "";
      };
    }
    specs_.push_back(std::move(s));
    return *this;
  }
  Spec& spec(const std::string& name) {
    for (Spec& s : specs_)
      if (s.name == name) return s;
    throw std::logic_error("option --" + name + " was not declared");
  }
  const Spec& spec(const std::string& name) const { return const_cast<Args*>(this)->spec(name); }

  void declare(CLI::App& app, const Spec& s) {
    const std::string names = (s.positional ? s.name + "," : std::string()) + "--" + s.name;
    CLI::Option* o = nullptr;
    if (s.kind == Kind::flag) {
      o = app.add_flag("--" + s.name, s.help);
    } else if (s.kind == Kind::list) {
      o = app.add_option(names, lists_[s.name], s.help)->delimiter(',')->type_size(1)->allow_extra_args(false);
    } else {
      o = app.add_option(names, values_[s.name], s.help);
      if (required(s)) o->required();
    }
    if (s.check) o->check(CLI::Validator([check = s.check](std::string& v) { return check(v); }, ""));
  }

  template <class T>
  static bool parse_number(const std::string& v, T& x) {
    const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), x);
    if constexpr (std::is_floating_point_v<T>)
      if (ec == std::errc() && !std::isfinite(x)) return false;
    return !v.empty() && ec == std::errc() && end == v.data() + v.size();
  }
  template <class T>
  T converted(const std::string& name, const char* what) const {
    const std::string v = get(name);
    T x{};
    if (!parse_number(v, x)) throw UsageError("option --" + name + " expects " + std::string(what) + ", got '" + v + "'");
    return x;
  }
  template <class T>
  static std::string text(T v) {
    if constexpr (std::is_floating_point_v<T>) {
      char buf[32];
      return {buf, std::to_chars(buf, buf + sizeof buf, v).ptr};
    } else {
      return std::to_string(v);
    }
  }
  template <class T>
  Args& typed(const std::string& name, const std::string& help, Kind kind, const char* hint, const char* what,
              Range<T> range, std::optional<T> default_value) {
    Spec s(name, help, kind, hint, default_value ? std::optional(text(*default_value)) : std::nullopt);
    s.bounds = "[" + text(range.min) + ", " + text(range.max) + "]";
    s.check = [range, what, bounds = s.bounds](const std::string& v) -> std::string {
      T x{};
      if (parse_number(v, x) && x >= range.min && x <= range.max) return "";
      return "expects " + std::string(what) + " in " + bounds + ", got '" + v + "'";
    };
    return add(std::move(s));
  }

  std::string usage_, description_;
  std::vector<Spec> specs_;
  std::map<std::string, std::string> values_;
  std::map<std::string, std::vector<std::string>> lists_;
  std::vector<std::string> given_;
};

}  // namespace progd::cli
