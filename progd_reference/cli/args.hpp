#pragma once
// A small declarative option parser for the progd subcommands: `--name VALUE`, `--flag`, repeated options,
// generated --help text, and errors that name the option.
#include <cstdlib>
#include <iostream>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace progd::cli {

class UsageError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

class Args {
public:
  Args(std::string usage_line, std::string description)
      : usage_(std::move(usage_line)), description_(std::move(description)) {}

  /// Declares `--name VALUE`. Without a default the option is required.
  Args& option(const std::string& name, const std::string& help, std::optional<std::string> default_value = {}) {
    specs_.push_back({name, help, default_value, false, false});
    return *this;
  }
  /// Declares `--name VALUE` that may be given several times (or with comma-separated values).
  Args& list(const std::string& name, const std::string& help) {
    specs_.push_back({name, help, std::nullopt, false, true});
    return *this;
  }
  /// Declares a boolean `--name`.
  Args& flag(const std::string& name, const std::string& help) {
    specs_.push_back({name, help, std::nullopt, true, false});
    return *this;
  }

  /// Parses; returns false when --help was given (help already printed). Throws UsageError otherwise.
  bool parse(const std::vector<std::string>& argv) {
    for (std::size_t i = 0; i < argv.size(); ++i) {
      const std::string& a = argv[i];
      if (a == "--help" || a == "-h") {
        print_help(std::cout);
        return false;
      }
      if (a.rfind("--", 0) != 0) throw UsageError("unexpected argument '" + a + "'");
      std::string name = a.substr(2), value;
      bool inline_value = false;
      if (auto eq = name.find('='); eq != std::string::npos) {
        value = name.substr(eq + 1);
        name = name.substr(0, eq);
        inline_value = true;
      }
      const Spec* spec = find(name);
      if (!spec) throw UsageError("unknown option --" + name);
      if (spec->is_flag) {
        if (inline_value) throw UsageError("option --" + name + " takes no value");
        flags_[name] = true;
        continue;
      }
      if (!inline_value) {
        if (i + 1 >= argv.size()) throw UsageError("option --" + name + " needs a value");
        value = argv[++i];
      }
      if (spec->is_list) {
        std::size_t start = 0;
        while (start <= value.size()) {
          const auto comma = value.find(',', start);
          const auto piece = value.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
          if (!piece.empty()) lists_[name].push_back(piece);
          if (comma == std::string::npos) break;
          start = comma + 1;
        }
      } else {
        values_[name] = value;
      }
    }
    for (const Spec& s : specs_)
      if (!s.is_flag && !s.is_list && !s.default_value && !values_.count(s.name))
        throw UsageError("missing required option --" + s.name);
    return true;
  }

  std::string get(const std::string& name) const {
    if (auto it = values_.find(name); it != values_.end()) return it->second;
    const Spec* s = find(name);
    if (s && s->default_value) return *s->default_value;
    throw std::logic_error("option --" + name + " was not declared with a default");
  }
  bool has(const std::string& name) const { return values_.count(name) || lists_.count(name) || flags_.count(name); }
  bool flag_set(const std::string& name) const { return flags_.count(name) > 0; }
  std::vector<std::string> get_list(const std::string& name) const {
    auto it = lists_.find(name);
    return it == lists_.end() ? std::vector<std::string>{} : it->second;
  }
  long long get_int(const std::string& name) const {
    const std::string v = get(name);
    char* end = nullptr;
    const long long x = std::strtoll(v.c_str(), &end, 10);
    if (v.empty() || *end != '\0') throw UsageError("option --" + name + " expects an integer, got '" + v + "'");
    return x;
  }
  double get_double(const std::string& name) const {
    const std::string v = get(name);
    char* end = nullptr;
    const double x = std::strtod(v.c_str(), &end);
    if (v.empty() || *end != '\0') throw UsageError("option --" + name + " expects a number, got '" + v + "'");
    return x;
  }

  void print_help(std::ostream& os) const {
    os << "usage: " << usage_ << "\n\n" << description_ << "\n\noptions:\n";
    for (const Spec& s : specs_) {
      std::string left = "  --" + s.name + (s.is_flag ? "" : " VALUE");
      if (left.size() < 24) left.resize(24, ' ');
      os << left << " " << s.help;
      if (s.default_value) os << " (default: " << *s.default_value << ")";
      if (s.is_list) os << " (repeatable, comma-separated)";
      if (!s.is_flag && !s.is_list && !s.default_value) os << " (required)";
      os << "\n";
    }
    os << "  --help                   show this help\n";
  }

private:
  struct Spec {
    std::string name, help;
    std::optional<std::string> default_value;
    bool is_flag, is_list;
  };
  const Spec* find(const std::string& name) const {
    for (const Spec& s : specs_)
      if (s.name == name) return &s;
    return nullptr;
  }

  std::string usage_, description_;
  std::vector<Spec> specs_;
  std::map<std::string, std::string> values_;
  std::map<std::string, std::vector<std::string>> lists_;
  std::map<std::string, bool> flags_;
};

}  // namespace progd::cli
