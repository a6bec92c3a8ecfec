// What the recorder's generic code (protobuf log, CSV export) asks of a member's C++ type:
// a wire struct (it has a wire::Describe, generated from the IDL), a sequence, a fixed array.
#pragma once

#include <array>
#include <cstddef>
#include <type_traits>
#include <vector>

#include "idl/dds/messages.hpp"

namespace brids::record {

template <typename T>
concept WireStruct = requires {
  wire::Describe<T>::kName;
};

template <typename T>
struct IsVector : std::false_type {};
template <typename E>
struct IsVector<std::vector<E>> : std::true_type {};

template <typename T>
struct IsArray : std::false_type {};
template <typename E, std::size_t N>
struct IsArray<std::array<E, N>> : std::true_type {};

}  // namespace brids::record
