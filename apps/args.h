#pragma once
// Minimal option parsing shared by the subcommands: --name value and --flag, positional rest.
#include <cmath>
#include <cstdlib>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "util/errors.h"

namespace rfpt {

class Args {
 public:
  // value_options take an argument; flags do not. Unknown options are usage errors.
  Args(int argc, char** argv, int first, const std::set<std::string>& value_options, const std::set<std::string>& flags) {
    for (int i = first; i < argc; ++i) {
      std::string a = argv[i];
      if (a.size() > 2 && a.rfind("--", 0) == 0) {
        std::string name = a.substr(2), value;
        size_t eq = name.find('=');
        bool has_eq = eq != std::string::npos;
        if (has_eq) { value = name.substr(eq + 1); name = name.substr(0, eq); }
        if (flags.count(name)) {
          if (has_eq) throw InputError("--" + name + " takes no value");
          flags_.insert(name);
        } else if (value_options.count(name)) {
          if (!has_eq) {
            // "--out --png x.png" is a missing value, not a file named "--png" (use --out=--png for that).
            if (i + 1 >= argc || std::string(argv[i + 1]).rfind("--", 0) == 0) throw InputError("--" + name + " needs a value");
            value = argv[++i];
          }
          values_[name] = value;
        } else {
          throw InputError("unknown option --" + name + " (see --help)");
        }
      } else {
        positional_.push_back(a);
      }
    }
  }
  bool flag(const std::string& n) const { return flags_.count(n) > 0; }
  bool has(const std::string& n) const { return values_.count(n) > 0; }
  std::string get(const std::string& n, const std::string& def = "") const {
    auto it = values_.find(n);
    return it == values_.end() ? def : it->second;
  }
  double number(const std::string& n, double def) const {
    if (!has(n)) return def;
    const std::string& s = values_.at(n);
    char* end = nullptr;
    double v = std::strtod(s.c_str(), &end);
    if (s.empty() || *end != '\0' || !std::isfinite(v)) throw InputError("--" + n + " must be a number, got '" + s + "'");
    return v;
  }
  uint64_t count(const std::string& n, uint64_t def, uint64_t min_value, uint64_t max_value) const {
    if (!has(n)) return def;
    const std::string& s = values_.at(n);
    char* end = nullptr;
    unsigned long long v = std::strtoull(s.c_str(), &end, 10);
    if (s.empty() || *end != '\0' || s[0] == '-' || v < min_value || v > max_value)
      throw InputError("--" + n + " must be an integer in [" + std::to_string(min_value) + ", " + std::to_string(max_value) + "], got '" + s + "'");
    return v;
  }
  // A given option's value, "" for a given flag, nullopt if absent (apply_method_options reads these).
  std::optional<std::string> given(const std::string& n) const {
    if (flag(n)) return std::string();
    if (has(n)) return get(n);
    return std::nullopt;
  }
  const std::vector<std::string>& positional() const { return positional_; }

 private:
  std::map<std::string, std::string> values_;
  std::set<std::string> flags_;
  std::vector<std::string> positional_;
};

// "WxH" with both in [1, 16384].
inline void parse_size(const std::string& s, uint32_t* w, uint32_t* h) {
  size_t x = s.find('x');
  auto bad = [&]() { return InputError("--size must be WxH with 1 <= W, H <= 16384, got '" + s + "'"); };
  if (x == std::string::npos || x == 0 || x + 1 >= s.size()) throw bad();
  std::string a = s.substr(0, x), b = s.substr(x + 1);
  for (char c : a + b)
    if (c < '0' || c > '9') throw bad();
  if (a.size() > 6 || b.size() > 6) throw bad();
  unsigned long W = std::stoul(a), H = std::stoul(b);
  if (W < 1 || H < 1 || W > 16384 || H > 16384) throw bad();
  *w = (uint32_t)W;
  *h = (uint32_t)H;
}

}  // namespace rfpt
