#pragma once
// Two kinds of failure reach the user with different exit codes: bad input or usage (2) and a
// device or driver failure (3). Messages are one line and name the file and the cause.
#include <stdexcept>
#include <string>

namespace rfpt {
struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};
struct DeviceError : std::runtime_error {
  using std::runtime_error::runtime_error;
};
constexpr int kExitOk = 0;
constexpr int kExitBadInput = 2;
constexpr int kExitDevice = 3;
}  // namespace rfpt
