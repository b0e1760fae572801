#pragma once
// Input that an algorithm refuses on principle (too few poses, too little rotation, collinear
// fiducials, ...), as opposed to a failure of the program. The message says why, in words a
// technician can act on. Command-line tools exit with code 2 on it.

#include <stdexcept>

namespace ostnav {

class RefusedInput : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace ostnav
