#pragma once
// Value parsers of MethodOption::apply, with the command line's messages.
#include <cstdint>
#include <string>

namespace rfpt {

double option_number(const char* name, const std::string& value);  // a finite number
uint64_t option_count(const char* name, const std::string& value, uint64_t min_value, uint64_t max_value);  // an integer in range

}  // namespace rfpt
