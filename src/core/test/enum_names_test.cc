#include "core/enum_names.h"

#include <gtest/gtest.h>

namespace refold {
namespace {

enum class Fruit { kApple, kPear, kFig };
constexpr EnumNames<Fruit, 3> kFruitNames = {
    {{Fruit::kApple, "apple"}, {Fruit::kPear, "pear"}, {Fruit::kFig, "fig"}}};

TEST(EnumNames, ParsesAndNamesEveryValue) {
  for (const auto& [value, name] : kFruitNames) {
    EXPECT_EQ(ParseEnum(kFruitNames, name, "fruit"), value);
    EXPECT_EQ(EnumName(kFruitNames, value), name);
  }
  EXPECT_EQ(EnumName(kFruitNames, static_cast<Fruit>(7)), "?");
}

TEST(EnumNames, AnUnknownNameListsTheKnownOnes) {
  try {
    ParseEnum(kFruitNames, "plum", "fruit");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "unknown fruit 'plum' (known: apple, pear, fig)");
  }
}

}  // namespace
}  // namespace refold
