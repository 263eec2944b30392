#pragma once
// The spellings of an enum's values: one table per enum, from which every
// conversion of the project is made (the CLI's flags and help, JSON files,
// the Python bindings, messages).
//
// An enum E declares its table next to itself, in its own namespace,
//
//   enum class ChainSolver { kAuto, kStateReduction, kSparseLU, kExtended };
//   const SpellingTable<ChainSolver>& Spellings(ChainSolver);  // found by ADL
//   using taskgeo::ToString;                                   // mdp::ToString(solver)
//
// and defines it in its source file, one row a spelling:
//
//   const SpellingTable<ChainSolver>& Spellings(ChainSolver) {
//     static const SpellingTable<ChainSolver> table{"chain solver", {{ChainSolver::kAuto, "auto"},
//         {ChainSolver::kStateReduction, "state-reduction"}, {ChainSolver::kStateReduction, "gth"}, ...}};
//     return table;
//   }
//
// Then ToString(value) is the canonical spelling, FromString<E>(text) takes the
// canonical spelling or an alias and throws taskgeo::Error
// "unknown chain solver 'x' (expected auto, state-reduction or sparse-lu)",
// Names<E>() is "auto, state-reduction or sparse-lu" for help texts, and
// Values<E>() the values in the table's order. Adding a value to an enum is
// one row in its table.
#include <cstddef>
#include <initializer_list>
#include <string>
#include <type_traits>
#include <vector>

#include "taskgeo/core/error.h"

namespace taskgeo {

// One row: a value and a spelling. A value's first row is its canonical
// spelling (what ToString writes); later rows of the same value are aliases
// that FromString also accepts (kept for files and scripts that use them).
template <class E>
struct Spelling {
  E value;
  const char* name;
};

template <class E>
class SpellingTable {
 public:
  // `what` names a value in messages ("chain solver"); `rows` are listed in
  // help texts in their order; where `parsed` is given, FromString accepts only
  // the values it accepts (the others are written, never read: a chain solver
  // the library picks itself, say).
  SpellingTable(const char* what, std::initializer_list<Spelling<E>> rows, bool (*parsed)(E) = nullptr)
      : what_(what), rows_(rows), parsed_(parsed) {}

  const char* what() const { return what_; }
  const std::vector<Spelling<E>>& rows() const { return rows_; }
  bool IsCanonical(size_t row) const {
    for (size_t k = 0; k < row; ++k)
      if (rows_[k].value == rows_[row].value) return false;
    return true;
  }
  bool IsParsed(E value) const { return !parsed_ || parsed_(value); }

 private:
  const char* what_;
  std::vector<Spelling<E>> rows_;
  bool (*parsed_)(E);
};

template <class E, class = void>
struct HasSpellings : std::false_type {};
template <class E>
struct HasSpellings<E, std::void_t<decltype(Spellings(E{}))>> : std::true_type {};

// The canonical spelling of `value` ("unknown" for a value without a row,
// which only a cast from an integer can make).
template <class E, std::enable_if_t<HasSpellings<E>::value, int> = 0>
std::string ToString(E value) {
  for (const Spelling<E>& s : Spellings(E{}).rows())
    if (s.value == value) return s.name;
  return "unknown";
}

// "a, b or c": the canonical spellings, in the table's order, of the values
// that FromString takes and `keep` accepts (all when it is null).
template <class E>
std::string Names(bool (*keep)(E) = nullptr) {
  const SpellingTable<E>& table = Spellings(E{});
  std::vector<const char*> names;
  for (size_t k = 0; k < table.rows().size(); ++k) {
    const Spelling<E>& s = table.rows()[k];
    if (table.IsCanonical(k) && table.IsParsed(s.value) && (!keep || keep(s.value))) names.push_back(s.name);
  }
  std::string out;
  for (size_t i = 0; i < names.size(); ++i)
    out += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + std::string(names[i]);
  return out;
}

// The value spelled `text` (canonically or by an alias).
template <class E>
E FromString(const std::string& text) {
  const SpellingTable<E>& table = Spellings(E{});
  for (const Spelling<E>& s : table.rows())
    if (text == s.name && table.IsParsed(s.value)) return s.value;
  throw Error("unknown " + std::string(table.what()) + " '" + text + "' (expected " + Names<E>() + ")");
}

// Every value of E with a row, once each, in the table's order.
template <class E>
std::vector<E> Values() {
  const SpellingTable<E>& table = Spellings(E{});
  std::vector<E> out;
  for (size_t k = 0; k < table.rows().size(); ++k)
    if (table.IsCanonical(k)) out.push_back(table.rows()[k].value);
  return out;
}

}  // namespace taskgeo
