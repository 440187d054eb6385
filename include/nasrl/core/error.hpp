#pragma once
// nasrl::Error: every invalid argument or corrupted input is reported with this type, and the
// message names the offending value and what was expected.

#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

namespace nasrl {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

namespace core {

// Builds a message from streamable parts: fail("Dense: input has ", r, " rows, expected ", n).
template <class... Parts>
[[noreturn]] void fail(Parts&&... parts) {
  std::ostringstream message;
  (message << ... << std::forward<Parts>(parts));
  throw Error(message.str());
}

template <class... Parts>
void require(bool condition, Parts&&... parts) {
  if (!condition) fail(std::forward<Parts>(parts)...);
}

}  // namespace core
}  // namespace nasrl
