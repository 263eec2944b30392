// The spelling tables (core/spellings.h) and options schemas (core/schema.h)
// on a small enum and struct of their own: canonical spellings, aliases, a
// written-only value, the one wording of an unknown spelling, and the JSON
// made from a schema (keys, nesting, enums by name, absent keys kept).
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "taskgeo/core/error.h"
#include "taskgeo/core/schema.h"

namespace taskgeo::schema_test {

enum class Colour { kRed, kGreen, kBlue, kChosen };

const SpellingTable<Colour>& Spellings(Colour) {
  static const SpellingTable<Colour> table{"colour",
                                           {{Colour::kRed, "red"},
                                            {Colour::kGreen, "green"},
                                            {Colour::kGreen, "vert"},
                                            {Colour::kBlue, "blue"},
                                            {Colour::kChosen, "chosen"}},
                                           [](Colour c) { return c != Colour::kChosen; }};
  return table;
}

struct Inner {
  Colour colour = Colour::kGreen;
  int count = 3;
};
inline auto Schema(const Inner*) {
  return std::make_tuple(Field("colour", &Inner::colour, "a colour"), Field("count", &Inner::count, "how many"));
}

struct Outer {
  Inner inner;
  double scale = 0.5;
  std::vector<int> sizes = {4, 2};
  std::string label;
};
inline auto Schema(const Outer*) {
  return std::make_tuple(Field("inner", &Outer::inner, "", nullptr), Field("scale", &Outer::scale, "a scale"),
                         Field("sizes", &Outer::sizes, "sizes", nullptr),
                         Field("label", &Outer::label, "a label", "--name"));
}

namespace {

TEST(Spellings, CanonicalNamesAliasesAndTheOneWordingOfAnUnknownName) {
  EXPECT_EQ(ToString(Colour::kGreen), "green");
  EXPECT_EQ(ToString(Colour::kChosen), "chosen");  // written, never read
  EXPECT_EQ(FromString<Colour>("vert"), Colour::kGreen);
  EXPECT_EQ(FromString<Colour>("blue"), Colour::kBlue);
  EXPECT_EQ(Names<Colour>(), "red, green or blue");
  EXPECT_EQ(Names<Colour>([](Colour c) { return c != Colour::kRed; }), "green or blue");
  const std::vector<Colour> values = Values<Colour>();
  EXPECT_EQ(values, (std::vector<Colour>{Colour::kRed, Colour::kGreen, Colour::kBlue, Colour::kChosen}));
  for (const char* bad : {"chosen", "Red", ""}) {
    try {
      FromString<Colour>(bad);
      ADD_FAILURE() << bad << " was accepted";
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()), "unknown colour '" + std::string(bad) + "' (expected red, green or blue)");
    }
  }
}

TEST(Schema, JsonKeysNestingEnumsByNameAndAbsentKeysKept) {
  Outer o;
  o.inner.colour = Colour::kBlue;
  o.label = "x";
  EXPECT_EQ(WriteJson(o).dump(), R"({"inner":{"colour":"blue","count":3},"label":"x","scale":0.5,"sizes":[4,2]})");
  Outer back;
  ReadJson(nlohmann::json::parse(R"({"inner": {"colour": "vert"}, "scale": 2})"), &back);
  EXPECT_EQ(back.inner.colour, Colour::kGreen);
  EXPECT_EQ(back.inner.count, 3);
  EXPECT_EQ(back.scale, 2.0);
  EXPECT_EQ(back.sizes, (std::vector<int>{4, 2}));
  EXPECT_THROW(ReadJson(nlohmann::json::parse(R"({"inner": {"colour": "chosen"}})"), &back), Error);
  EXPECT_THROW(ReadJson(nlohmann::json::parse(R"({"scale": "big"})"), &back), nlohmann::json::exception);
}

TEST(Schema, FlagNamesFromKeysUnlessSpelledOrNone) {
  std::vector<std::string> flags;
  ForEachField<Outer>([&](const auto& f) { flags.push_back(f.FlagName()); });
  EXPECT_EQ(flags, (std::vector<std::string>{"", "--scale", "", "--name"}));
  std::vector<std::string> inner;
  ForEachField<Inner>([&](const auto& f) { inner.push_back(f.FlagName()); });
  EXPECT_EQ(inner, (std::vector<std::string>{"--colour", "--count"}));
}

}  // namespace
}  // namespace taskgeo::schema_test
