#pragma once
/// \file
/// A minimal compile-time list of types, used by Schema to hold node types and relations.

#include <cstddef>
#include <tuple>
#include <type_traits>

namespace dyngraph {

/// A list of types. Only a carrier: queries are the free templates below.
template <class... Ts>
struct TypeList {
  static constexpr std::size_t size = sizeof...(Ts);
};

namespace detail {

template <class T, class... Ts>
constexpr std::size_t index_in() {
  constexpr bool matches[] = {std::is_same_v<T, Ts>..., false};
  for (std::size_t i = 0; i < sizeof...(Ts); ++i)
    if (matches[i]) return i;
  return sizeof...(Ts);
}

template <class... Ts>
constexpr bool all_distinct() {
  constexpr std::size_t n = sizeof...(Ts);
  if constexpr (n == 0) {
    return true;
  } else {
    constexpr std::size_t first[] = {index_in<Ts, Ts...>()...};
    for (std::size_t i = 0; i < n; ++i)
      if (first[i] != i) return false;
    return true;
  }
}

template <class Tuple>
struct tuple_to_list;
template <class... Ts>
struct tuple_to_list<std::tuple<Ts...>> {
  using type = TypeList<Ts...>;
};

}  // namespace detail

/// The types of `TypeList<Ts...>` for which `Pred<T>::value` is true, in order.
template <template <class> class Pred, class... Ts>
using filter_types = typename detail::tuple_to_list<decltype(std::tuple_cat(
    std::declval<std::conditional_t<Pred<Ts>::value, std::tuple<Ts>, std::tuple<>>>()...))>::type;

/// Calls `f(std::type_identity<T>{})` for every T of the list, in order.
template <class... Ts, class F>
constexpr void for_each_type(TypeList<Ts...>, F&& f) {
  (f(std::type_identity<Ts>{}), ...);
}

}  // namespace dyngraph
