// Split keeps empty parts (callers name the one that is missing).
#include "core/split.h"

#include <gtest/gtest.h>

namespace ostnav {
namespace {

TEST(Split, KeepsEmptyPartsAndTheWholeTextWithoutSeparator) {
  EXPECT_EQ(Split("a,b,,c", ','), (std::vector<std::string>{"a", "b", "", "c"}));
  EXPECT_EQ(Split("", ','), (std::vector<std::string>{""}));
  EXPECT_EQ(Split("9x6", 'x'), (std::vector<std::string>{"9", "6"}));
  EXPECT_EQ(Split(":5", ':'), (std::vector<std::string>{"", "5"}));
  EXPECT_EQ(Split("abc", ','), (std::vector<std::string>{"abc"}));
}

}  // namespace
}  // namespace ostnav
