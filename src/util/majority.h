// Majority votes over counted keys: the parent room of an object (its faces' rooms), the floor
// of a room, the neighbour a small room joins, a detection's class after relabelling.
#pragma once

#include <map>

namespace sg3d {

// The key with the largest count; among equal counts the smallest key. `none` when no key has
// a positive count.
template <typename K, typename N>
K Majority(const std::map<K, N>& votes, K none) {
  K best = none;
  N most = 0;
  for (const auto& [key, n] : votes) {
    if (n > most) best = key, most = n;
  }
  return best;
}

// The same, except that `preferred` wins every tie it is part of, and is the answer when no key
// has a positive count.
template <typename K, typename N>
K MajorityPreferring(const std::map<K, N>& votes, K preferred) {
  const K best = Majority(votes, preferred);
  auto it = votes.find(preferred);
  if (it != votes.end() && best != preferred && votes.at(best) == it->second) return preferred;
  return best;
}

}  // namespace sg3d
