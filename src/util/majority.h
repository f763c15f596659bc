// Majority votes over counted keys: the parent room of an object (its faces' rooms), the floor
// of a room, the neighbour a small room joins, a detection's class after relabelling. And the
// sets of two runs of one labelling that are the same thing (SameThings).
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <vector>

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

// The earlier sets and the new sets of one labelling (faces into rooms, faces into objects) that
// are the same thing: each holds more than half of the other's members, so each set has at most
// one match. What people set on an earlier room or object goes to its match on a rerun.
class SameThings {
 public:
  // member_new[m]: member m's new set, −1 for none.
  explicit SameThings(const std::vector<int32_t>& member_new) : member_new_(member_new) {
    for (int32_t n : member_new) {
      if (n < 0) continue;
      if (static_cast<size_t>(n) >= new_size_.size()) new_size_.resize(n + 1, 0);
      ++new_size_[n];
    }
  }
  // One member of an earlier set (each member once per set); members out of range count for
  // the earlier set only.
  void Add(int64_t old_set, int64_t member) {
    Old& o = old_[old_set];
    ++o.members;
    if (member >= 0 && member < static_cast<int64_t>(member_new_.size()) &&
        member_new_[member] >= 0) {
      ++o.in_new[member_new_[member]];
    }
  }
  // Earlier set → its new match, for those that have one.
  std::map<int64_t, int32_t> Matches() const {
    std::map<int64_t, int32_t> out;
    for (const auto& [id, o] : old_) {
      for (const auto& [n, shared] : o.in_new) {
        if (2 * shared > o.members && 2 * shared > new_size_[n]) out[id] = n;
      }
    }
    return out;
  }

 private:
  struct Old {
    size_t members = 0;
    std::map<int32_t, size_t> in_new;  // new set → shared members
  };
  const std::vector<int32_t>& member_new_;
  std::vector<size_t> new_size_;
  std::map<int64_t, Old> old_;
};

}  // namespace sg3d
