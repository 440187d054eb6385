#pragma once
// nasrl::Error: every invalid argument or corrupted input is reported with this type, and the
// message names the offending value and what was expected.

#include <concepts>
#include <initializer_list>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>

namespace nasrl {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

namespace core {

// One piece of an error message. Text and numbers are kept as they are and formatted by one
// non-template function, so that the hundreds of distinct argument lists of require() and fail()
// do not each instantiate their own stream code; anything else streamable is formatted here.
class MessagePart {
 public:
  MessagePart(const char* text) : kind_(Kind::text), text_(text) {}
  MessagePart(std::string_view text) : kind_(Kind::text), text_(text) {}
  MessagePart(const std::string& text) : kind_(Kind::text), text_(text) {}
  MessagePart(char c) : kind_(Kind::character), character_(c) {}
  MessagePart(bool b) : kind_(Kind::text), text_(b ? "1" : "0") {}
  template <std::signed_integral T>
  MessagePart(T value) : kind_(Kind::signed_integer), signed_(value) {}
  template <std::unsigned_integral T>
  MessagePart(T value) : kind_(Kind::unsigned_integer), unsigned_(value) {}
  MessagePart(double value) : kind_(Kind::floating), floating_(value) {}
  // Anything else streamable: formatted only if the message is built (the part refers to the
  // caller's value, which outlives the full expression of the require() or fail() call).
  template <class T>
  requires(!std::convertible_to<const T&, std::string_view> && !std::is_arithmetic_v<T>)
      MessagePart(const T& value)
      : kind_(Kind::other),
        other_(&value),
        format_other_([](std::ostream& out, const void* v) { out << *static_cast<const T*>(v); }) {}

  friend std::ostream& operator<<(std::ostream& out, const MessagePart& part) {
    switch (part.kind_) {
      case Kind::text:
        return out << part.text_;
      case Kind::character:
        return out << part.character_;
      case Kind::signed_integer:
        return out << part.signed_;
      case Kind::unsigned_integer:
        return out << part.unsigned_;
      case Kind::floating:
        return out << part.floating_;
      case Kind::other:
        part.format_other_(out, part.other_);
        return out;
    }
    return out;
  }

 private:
  enum class Kind { text, character, signed_integer, unsigned_integer, floating, other };
  Kind kind_;
  std::string_view text_;
  char character_ = 0;
  long long signed_ = 0;
  unsigned long long unsigned_ = 0;
  double floating_ = 0;
  const void* other_ = nullptr;
  void (*format_other_)(std::ostream&, const void*) = nullptr;
};

[[noreturn, gnu::cold, gnu::noinline]] inline void fail_with(
    std::initializer_list<MessagePart> parts) {
  std::ostringstream message;
  for (const MessagePart& part : parts) message << part;
  throw Error(message.str());
}

// Builds a message from streamable parts: fail("Dense: input has ", r, " rows, expected ", n).
// Out of line and cold: a failed check costs its callers one call, not the message's parts.
template <class... Parts>
[[noreturn, gnu::cold, gnu::noinline]] void fail(const Parts&... parts) {
  fail_with({MessagePart(parts)...});
}

template <class... Parts>
void require(bool condition, const Parts&... parts) {
  if (!condition) [[unlikely]]
    fail(parts...);
}

}  // namespace core
}  // namespace nasrl
