// MDP JSON read strictly, sizes checked before allocating, and the content
// checksum a checkpoint records.
#include <gtest/gtest.h>

#include <string>

#include "taskgeo/core/error.h"
#include "taskgeo/mdp/builders.h"
#include "taskgeo/mdp/io.h"

namespace taskgeo {
namespace {

std::string TwoStates(const std::string& num_states, const std::string& first_transition) {
  return "{\"num_states\": " + num_states + ", \"num_actions\": 1, \"transitions\": [" + first_transition +
         ", [0,0,1,0.3], [1,0,0,1.0]], \"features\": [[1],[0]]}";
}

// The message of the Error MdpFromJson throws ("" if none).
std::string Refusal(const std::string& text) {
  try {
    mdp::MdpFromJson(text, "m.json");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(MdpJson, IntegersMustBeIntegersAndProbabilitiesNumbers) {
  const mdp::Mdp m = mdp::MdpFromJson(TwoStates("2", "[0,0,0,0.7]"));
  EXPECT_EQ(m.num_states(), 2);
  EXPECT_EQ(m.begin(0)->probability, 0.7);
  EXPECT_EQ(Refusal(TwoStates("2.7", "[0,0,0,0.7]")), "m.json: num_states must be an integer, got 2.7");
  EXPECT_EQ(Refusal(TwoStates("2", "[0.5,0,0,0.7]")),
            "m.json: transition [0.5,0,0,0.7]: s must be an integer, got 0.5");
  EXPECT_EQ(Refusal(TwoStates("2", "[0,0,true,0.7]")),
            "m.json: transition [0,0,true,0.7]: s_next must be an integer, got true");
  EXPECT_EQ(Refusal(TwoStates("2", "[0,0,0,\"0.7\"]")),
            "m.json: transition [0,0,0,\"0.7\"]: p must be a number, got \"0.7\"");
  EXPECT_EQ(Refusal(TwoStates("2", "[0,0,2,0.7]")), "m.json: transition [0,0,2,0.7]: s_next must lie in 0..1, got 2");
  EXPECT_NE(Refusal(TwoStates("2000000000", "[0,0,0,0.7]")).find("needs about 80 GB of memory"), std::string::npos);
}

TEST(Builders, SizesAreCheckedIn64Bits) {
  try {
    mdp::GridWorld({30000, 0.0});
    ADD_FAILURE() << "a 30000 x 30000 grid world was built";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("900000000 x 5 = 4.5e+09 state-action pairs"), std::string::npos) << e.what();
  }
  mdp::RandomMdpOptions o;
  o.num_states = 1000000000;
  EXPECT_THROW(mdp::RandomErgodicMdp(o), Error);
}

TEST(ContentChecksum, TellsMdpsOfOneNameApart) {
  const std::string a = mdp::ContentChecksum(mdp::GridWorld({5, 0.0}));
  EXPECT_EQ(a, mdp::ContentChecksum(mdp::GridWorld({5, 0.0})));
  EXPECT_NE(a, mdp::ContentChecksum(mdp::GridWorld({5, 0.2})));
  const std::string other =
      "{\"num_states\": 2, \"num_actions\": 1, \"transitions\": [[0,0,0,0.6], [0,0,1,0.4], "
      "[1,0,0,1.0]], \"features\": [[1],[0]]}";
  EXPECT_NE(mdp::ContentChecksum(mdp::MdpFromJson(TwoStates("2", "[0,0,0,0.7]"))),
            mdp::ContentChecksum(mdp::MdpFromJson(other)));
  EXPECT_EQ(a.size(), 8u);
}

}  // namespace
}  // namespace taskgeo
