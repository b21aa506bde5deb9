#pragma once
// EXPECT_THROWS_MESSAGE(statement, Exception, substring): `statement` throws `Exception` whose
// what() contains `substring` (Drake's DRAKE_EXPECT_THROWS_MESSAGE, without regular
// expressions): a test of a Validate() checks the message it promises, not only the type.

#include <gtest/gtest.h>

#include <string>

#define EXPECT_THROWS_MESSAGE(statement, Exception, substring)                       \
  do {                                                                               \
    try {                                                                            \
      statement;                                                                     \
      ADD_FAILURE() << #statement " did not throw";                                  \
    } catch (const Exception& e) {                                                   \
      EXPECT_NE(std::string(e.what()).find(substring), std::string::npos)            \
          << #statement " threw \"" << e.what() << "\", not one containing \""       \
          << (substring) << "\"";                                                    \
    }                                                                                \
  } while (false)
