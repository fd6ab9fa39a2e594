#pragma once

// stewart-telemetry's text reports format their lines printf-style.

#include <string>

#include <fmt/printf.h>

namespace stewart::telemetry {

// printf-style, of any length (fmt's printf: type-safe; a conversion that does not fit its
// argument throws fmt::format_error instead of printing garbage).
template <typename... Args>
std::string Format(const char* format, const Args&... args) {
  return fmt::sprintf(format, args...);
}

}  // namespace stewart::telemetry
