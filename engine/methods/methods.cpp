// The registry of methods, and the one parser of their options.
#include <cerrno>
#include <cmath>
#include <cstdlib>

#include "methods/atrous.h"
#include "methods/method.h"
#include "methods/method_options.h"
#include "methods/radiance_filtering.h"
#include "render/render_settings.h"
#include "util/errors.h"

namespace rfpt {

const MethodInfo& path_tracing_method();  // methods/path_tracing.cpp

const std::vector<const MethodInfo*>& all_methods() {
  static const std::vector<const MethodInfo*> methods = {&path_tracing_method(), &radiance_filtering_method(), &atrous_method()};
  return methods;
}

const MethodInfo& method_info(const RenderSettings& settings) { return method_info(settings.method); }

const MethodInfo* find_method(const std::string& name) {
  for (const MethodInfo* m : all_methods())
    if (name == m->name) return m;
  return nullptr;
}

std::string method_names(const char* separator) {
  std::string s;
  for (const MethodInfo* m : all_methods()) s += (s.empty() ? "" : separator) + std::string(m->name);
  return s;
}

std::string method_choices() {
  const auto& all = all_methods();
  std::string s;
  for (size_t i = 0; i < all.size(); ++i) s += (i == 0 ? "" : i + 1 == all.size() ? " or " : ", ") + std::string(all[i]->name);
  return s;
}

double option_number(const char* name, const std::string& s) {
  char* end = nullptr;
  double v = std::strtod(s.c_str(), &end);
  if (s.empty() || *end != '\0' || !std::isfinite(v)) throw InputError(std::string("--") + name + " must be a number, got '" + s + "'");
  return v;
}

uint64_t option_count(const char* name, const std::string& s, uint64_t min_value, uint64_t max_value) {
  char* end = nullptr;
  unsigned long long v = std::strtoull(s.c_str(), &end, 10);
  if (s.empty() || *end != '\0' || s[0] == '-' || v < min_value || v > max_value)
    throw InputError(std::string("--") + name + " must be an integer in [" + std::to_string(min_value) + ", " + std::to_string(max_value) +
                     "], got '" + s + "'");
  return v;
}

std::string help_entry(const std::string& head, const std::string& text) {
  const size_t column = 23;  // where --help's descriptions start
  std::string out = head + (head.size() + 2 <= column ? std::string(column - head.size(), ' ') : "  ");
  const std::string indent(column, ' ');
  std::string body = text;
  for (size_t at = 0; (at = body.find('\n', at)) != std::string::npos; at += indent.size() + 1) body.insert(at + 1, indent);
  return out + body + "\n";
}

std::string method_options_usage() {
  std::string out;
  for (const MethodInfo* m : all_methods())
    for (const MethodOption& o : m->options)
      out += help_entry(std::string("  --") + o.name + (o.value ? std::string(" ") + o.value : ""), std::string(m->name) + ": " + o.help);
  return out;
}

const MethodInfo& method_info(Method id) {
  for (const MethodInfo* m : all_methods())
    if (m->id == id) return *m;
  throw std::logic_error("a Method with no registry entry");
}

void apply_method_options(const std::function<std::optional<std::string>(const char* name)>& value, RenderSettings& settings,
                          bool methods_must_match) {
  const MethodInfo* stray = nullptr;  // a method other than the chosen one whose option was given
  for (const MethodInfo* m : all_methods())
    for (const MethodOption& o : m->options)
      if (std::optional<std::string> v = value(o.name)) {
        o.apply(*v, settings);
        if (m->id != settings.method && !stray) stray = m;
      }
  // Each method's settings are checked whatever the method: the viewer switches to them later.
  for (const MethodInfo* m : all_methods())
    if (std::string e = m->check(settings); !e.empty()) throw InputError(e);
  if (methods_must_match && stray) throw InputError("--" + std::string(stray->name) + "-* options need --method " + stray->name);
}

void method_option_names(std::vector<std::string>* values, std::vector<std::string>* flags) {
  for (const MethodInfo* m : all_methods())
    for (const MethodOption& o : m->options) (o.value ? values : flags)->push_back(o.name);
}

}  // namespace rfpt
