#pragma once
// Adaptive bisection of an interval: the one engine behind the adaptive
// quadratures (geometry/path.cpp's Gauss pieces, the discrete energy's
// segment rules, the lattice's adaptive Simpson on an edge). Each caller
// brings its rule:
//
//   split(I)                       -> (left, right): the halves of I with their estimates;
//   accept(I, left, right, depth)  -> true when I is done (the callback records it),
//                                     false to bisect it further.
//
// Intervals are visited depth first, left half first or right half first;
// the order fixes the order of the callbacks, and with it the rounding of a
// running total. The stack is kept between runs, so a caller that reuses
// one Bisection allocates nothing per interval.
#include <utility>
#include <vector>

namespace taskgeo {

enum class BisectionOrder { kLeftFirst, kRightFirst };

template <class Interval>
class Bisection {
 public:
  template <class Split, class Accept>
  void Run(const Interval& whole, Split&& split, Accept&& accept, BisectionOrder order = BisectionOrder::kLeftFirst) {
    stack_.assign(1, {whole, 0});
    while (!stack_.empty()) {
      const Pending p = stack_.back();
      stack_.pop_back();
      const std::pair<Interval, Interval> halves = split(p.interval);
      if (accept(p.interval, halves.first, halves.second, p.depth)) continue;
      if (order == BisectionOrder::kLeftFirst) {
        stack_.push_back({halves.second, p.depth + 1});
        stack_.push_back({halves.first, p.depth + 1});
      } else {
        stack_.push_back({halves.first, p.depth + 1});
        stack_.push_back({halves.second, p.depth + 1});
      }
    }
  }

 private:
  struct Pending {
    Interval interval;
    int depth;
  };
  std::vector<Pending> stack_;
};

}  // namespace taskgeo
