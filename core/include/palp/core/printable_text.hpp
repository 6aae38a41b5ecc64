#pragma once
// Text from a user (a config key, a value, a flag) shown in a message: a control character
// would act on the terminal (an escape sequence) or cut the message short (NUL ends a C
// string), so each is shown as an escape instead.

#include <string>
#include <string_view>

namespace palp::core {

// `text` with C0 controls, DEL and the C1 controls (UTF-8 C2 80..C2 9F) written as \xNN
// (\x00, \x1b, \x7f) or \u00NN (\u009b); everything else, other UTF-8 included, as it is.
std::string printable(std::string_view text);

// Whether `text` holds any character printable() would escape.
bool has_control_character(std::string_view text);

}  // namespace palp::core
