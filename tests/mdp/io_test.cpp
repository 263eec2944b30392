// MDP JSON read strictly, sizes checked before allocating, and the content
// checksum a checkpoint records.
#include <gtest/gtest.h>

#include <string>

#include "taskgeo/core/error.h"
#include "taskgeo/core/json.h"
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
  // 2e9 pairs cannot be declared by a 96-byte text: refused before the 80 GB row table is allocated.
  EXPECT_NE(Refusal(TwoStates("2000000000", "[0,0,0,0.7]"))
                .find("2000000000 pairs need at least 2.4e+10 bytes of JSON (a transition and a feature row each)"),
            std::string::npos);
}

TEST(MdpJson, DuplicateKeysAreRefusedNamingTheKey) {
  const std::string two_blocks =
      "{\"num_states\": 2, \"num_actions\": 1, \"transitions\": [[0,0,0,0.7],[0,0,1,0.3],[1,0,0,1.0]], "
      "\"transitions\": [[0,0,0,0.5],[0,0,1,0.5],[1,0,0,1.0]], \"features\": [[1],[0]]}";
  EXPECT_EQ(Refusal(two_blocks), "m.json: key 'transitions' appears twice in one object");
  EXPECT_EQ(Refusal("{\"num_states\": 2, \"num_states\": 2}"), "m.json: key 'num_states' appears twice in one object");
  // Equal keys in different objects are not duplicates; one nested object's are.
  EXPECT_EQ(ParseStrictJson("{\"a\": {\"k\": 1}, \"b\": {\"k\": 2}}", "x")["b"]["k"], 2);
  EXPECT_THROW(ParseStrictJson("[{\"k\": 1, \"k\": 2}]", "x"), Error);
}

TEST(MdpJson, FilesThatAreNotRegularAreRefusedBeforeReading) {
  auto refusal = [](const std::string& path) {
    try {
      mdp::LoadMdp(path);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(refusal("/dev/zero"),
            "cannot read '/dev/zero': not a regular file (a device or a pipe, which may never end)");
  EXPECT_EQ(refusal("/tmp"), "cannot read '/tmp': it is a directory, not a file");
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
