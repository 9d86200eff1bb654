#pragma once
// Every subcommand reports failures the same way: one line on stderr and the contract's exit
// code (2 bad input or usage, 3 device or driver failure).
#include <cstdio>
#include <exception>

#include "util/errors.h"

namespace rfpt {

template <typename Body>
int run_guarded(Body&& body) {
  try {
    return body();
  } catch (const InputError& e) {
    std::fprintf(stderr, "rfpt: error: %s\n", e.what());
    return kExitBadInput;
  } catch (const DeviceError& e) {
    std::fprintf(stderr, "rfpt: device error: %s\n", e.what());
    return kExitDevice;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rfpt: error: %s\n", e.what());
    return kExitDevice;
  }
}

}  // namespace rfpt
