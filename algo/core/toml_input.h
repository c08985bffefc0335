#pragma once
// The one front door to the TOML parser (toml++) for the camera file and the daemon
// configuration. Before toml++ sees a byte, the text is checked cheaply so that nothing
// reaches the parser that could exhaust its stack or touch its undefined corners:
//   - size (the caller's cap);
//   - well-formed UTF-8, no control characters but tab/LF/CR, no C1 controls, surrogates,
//     noncharacters or byte-order marks past the start;
//   - non-ASCII only inside strings and comments (TOML 1.0 bare keys are ASCII);
//   - at most kMaxTomlKeyParts parts in one dotted key or table header;
//   - at most kMaxTomlNesting levels of arrays and inline tables.
// Everything refused is reported as "FILE:LINE:COLUMN: what".
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include <toml++/toml.h>

#include "algo/core/result.h"

namespace posegraph {

inline constexpr int kMaxTomlKeyParts = 16;
inline constexpr int kMaxTomlNesting = 16;

// Checks TEXT (named NAME in messages) against the limits above and MAX_BYTES.
Status check_toml_text(std::string_view text, const std::string& name, std::uint64_t max_bytes);

// check_toml_text, then toml::parse; parse errors become "NAME:LINE:COLUMN: description".
Result<toml::table> parse_toml(std::string_view text, const std::string& name, std::uint64_t max_bytes);

// read_regular_file (WHAT names the kind of file), then parse_toml.
Result<toml::table> load_toml(const std::string& path, std::uint64_t max_bytes, const char* what);

}  // namespace posegraph
