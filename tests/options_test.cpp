#include "trajbench/options.h"

#include <gtest/gtest.h>

namespace trajbench {
namespace {

const std::vector<OptionSpec> kSpecs = {
    {"steps", OptionType::kInt, "4", "substeps", {}},
    {"rule", OptionType::kString, "trapezoid", "rule", {"euler", "trapezoid"}},
    {"tol", OptionType::kDouble, "1e-8", "tolerance", {}},
    {"verbose", OptionType::kBool, "false", "chatty", {}},
};

TEST(Options, DefaultsAndOverridesAreResolvedAndTyped) {
  Options o =
      Options::Resolve(kSpecs, {{"steps", "7"}, {"verbose", "yes"}}, false);
  EXPECT_EQ(o.GetInt("steps"), 7);
  EXPECT_EQ(o.GetString("rule"), "trapezoid");
  EXPECT_DOUBLE_EQ(o.GetDouble("tol"), 1e-8);
  EXPECT_TRUE(o.GetBool("verbose"));
  EXPECT_EQ(o.values().size(), 4u);
}

TEST(Options, ErrorsNameTheKeyAndTheValue) {
  auto message = [](const std::vector<std::pair<std::string, std::string>>& l,
                    bool extra = false) {
    try {
      Options::Resolve(kSpecs, l, extra);
    } catch (const OptionError& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  EXPECT_EQ(message({{"stepz", "1"}}),
            "unknown option 'stepz' (known: steps, rule, tol, verbose)");
  EXPECT_EQ(message({{"steps", "1.5"}}),
            "malformed value '1.5' for option 'steps': expected an integer");
  EXPECT_EQ(message({{"tol", "1e-8x"}}),
            "malformed value '1e-8x' for option 'tol': expected a number");
  EXPECT_EQ(message({{"tol", "nan"}}),
            "malformed value 'nan' for option 'tol': expected a number");
  EXPECT_EQ(message({{"rule", "rk4"}}),
            "malformed value 'rk4' for option 'rule': expected one of 'euler' "
            "'trapezoid'");
  EXPECT_EQ(message({{"verbose", "maybe"}}),
            "malformed value 'maybe' for option 'verbose': expected a bool "
            "(true/false, 1/0, yes/no, on/off)");
  EXPECT_EQ(message({{"anything", "1"}}, true), "(accepted)");
}

}  // namespace
}  // namespace trajbench
