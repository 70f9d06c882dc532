#pragma once
// The options-validation pattern. Every options aggregate has a commented default on each field
// and `std::optional<std::string> validate() const` that names the first bad field. Callers
// that take options call ensure_valid(), which turns a complaint into Error(usage).

#include <cmath>
#include <optional>
#include <sstream>
#include <string>

#include "charanim/core/error.hpp"

namespace charanim {

template <class Options>
void ensure_valid(const Options& options) {
  if (std::optional<std::string> problem = options.validate()) {
    throw Error(ErrorCode::usage, *problem);
  }
}

// Small helpers for validate() bodies: each returns a message when the check fails.
template <class T>
std::optional<std::string> check_range(const char* name, T value, T lo, T hi) {
  if constexpr (std::is_floating_point_v<T>) {
    if (!std::isfinite(value)) return std::string(name) + " must be a finite number";
  }
  if (value < lo || value > hi) {
    std::ostringstream s;
    s << name << " must be in [" << lo << ", " << hi << "], got " << value;
    return s.str();
  }
  return std::nullopt;
}

// Returns the first problem of a list of checks.
inline std::optional<std::string> first_problem(
    std::initializer_list<std::optional<std::string>> checks) {
  for (const auto& c : checks)
    if (c) return c;
  return std::nullopt;
}

}  // namespace charanim
