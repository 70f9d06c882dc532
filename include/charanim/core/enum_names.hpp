#pragma once
// The names of an enum's values, said once beside the enum and used everywhere a value is
// spelled: to_string and parsing, the config file, the CLI's choices and the report.
//
//   CHARANIM_ENUM_NAMES(LoopMode, {LoopMode::pingpong, "pingpong"}, {LoopMode::once, "once"});
//   enum_name(LoopMode::once)           → "once"
//   enum_from_name<LoopMode>("once")    → LoopMode::once (nullopt for an unknown name)
//   enum_choices<LoopMode>()            → "pingpong|once"

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace charanim {

// Specialised for each named enum by CHARANIM_ENUM_NAMES (in namespace charanim), with
// `table`, the values in the order the help texts list them.
template <class E>
struct EnumNames;

#define CHARANIM_ENUM_NAMES(E, ...)                                     \
  template <>                                                           \
  struct EnumNames<E> {                                                 \
    static constexpr std::pair<E, const char*> table[] = {__VA_ARGS__}; \
  }

template <class E>
concept NamedEnum = requires {
  EnumNames<E>::table;
};

template <NamedEnum E>
constexpr const char* enum_name(E value) {
  for (const auto& [e, name] : EnumNames<E>::table)
    if (e == value) return name;
  return "unknown";
}

template <NamedEnum E>
constexpr std::optional<E> enum_from_name(std::string_view name) {
  for (const auto& [e, n] : EnumNames<E>::table)
    if (name == n) return e;
  return std::nullopt;
}

// Every name, in table order.
template <NamedEnum E>
std::vector<std::string> enum_name_list() {
  std::vector<std::string> names;
  for (const auto& entry : EnumNames<E>::table) names.emplace_back(entry.second);
  return names;
}

// "a|b|c", for help texts and error messages.
template <NamedEnum E>
std::string enum_choices() {
  std::string joined;
  for (const auto& entry : EnumNames<E>::table) {
    if (!joined.empty()) joined += '|';
    joined += entry.second;
  }
  return joined;
}

}  // namespace charanim
