// The number of fields of an aggregate, for the compile-time checks that a visitor lists every field of a
// struct (State in its dumps, DynamicsDef in the scene schema). Not installed.
#pragma once

#include <cstddef>

namespace otfluid::detail {

// Each initialiser slot is tried with a value convertible to anything, until one more does not compile.
struct AnyField {
    template <class T>
    constexpr operator T&() const noexcept;
};
template <class T, class... Fields>
constexpr std::size_t aggregate_field_count() {
    if constexpr (requires { T{Fields{}..., AnyField{}}; }) return aggregate_field_count<T, Fields..., AnyField>();
    else return sizeof...(Fields);
}

}  // namespace otfluid::detail
