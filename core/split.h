#pragma once
// A text cut at every `separator`: "a,b,,c" -> {"a", "b", "", "c"}; "" -> {""}. Empty parts are
// kept, so that a caller can say which one is missing (board specs, option lists, ranges "A:B").
#include <string>
#include <vector>

namespace ostnav {

std::vector<std::string> Split(const std::string& text, char separator);

}  // namespace ostnav
