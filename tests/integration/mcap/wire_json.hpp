// Test equipment: a wire value as JSON in the form an independent decoder (Foxglove's
// @foxglove/omgidl-serialization, tests/js/mcap_check.mjs) gives it, member by member from the
// IDL (wire::ForEachMember and the generated member-type traits): 64-bit integers as strings
// (JSON numbers lose them), enums as numbers, doubles with 17 significant digits (null if not finite), nested
// structs as objects, sequences and arrays as lists. Used by brids_mcap_interop and the
// recorder's integration test.
#pragma once

#include <cmath>
#include <cstdio>
#include <string>
#include <string_view>
#include <type_traits>

#include "idl/dds/messages.hpp"

namespace brids::test_json {

inline std::string Quote(std::string_view s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

// A double with 17 significant digits; NaN and infinities (which JSON has not) as null.
inline std::string Num(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// 64-bit integers as strings.
template <typename I>
std::string Big(I v) {
  return Quote(std::to_string(v));
}

template <typename T>
std::string Json(const T& v);

template <typename M>
std::string JsonValue(const M& m) {
  if constexpr (wire::WireStruct<M>) {
    return Json(m);
  } else if constexpr (wire::IsSequence<M>::value || wire::IsArray<M>::value) {
    std::string out = "[";
    for (std::size_t i = 0; i < m.size(); ++i) out += (i ? "," : "") + JsonValue(m[i]);
    return out + "]";
  } else if constexpr (std::is_same_v<M, std::string>) {
    return Quote(m);
  } else if constexpr (std::is_same_v<M, bool>) {
    return m ? "true" : "false";
  } else if constexpr (std::is_enum_v<M>) {
    return std::to_string(static_cast<std::int64_t>(m));
  } else if constexpr (std::is_floating_point_v<M>) {
    return Num(m);
  } else if constexpr (sizeof(M) == 8) {
    return Big(m);
  } else {
    static_assert(std::is_integral_v<M>, "a member type the IDL does not have");
    return std::to_string(m);
  }
}

template <typename T>
std::string Json(const T& v) {
  std::string out;
  wire::ForEachMember(v, [&](std::string_view name, const auto& m) {
    out += (out.empty() ? "{\"" : ",\"") + std::string(name) + "\":" + JsonValue(m);
  });
  return out + "}";
}

}  // namespace brids::test_json
