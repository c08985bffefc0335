#include "algo/core/toml_input.h"

#include <cstdio>
#include <exception>
#include <vector>

#include "algo/core/read_file.h"

namespace posegraph {
namespace {

// Decodes one UTF-8 sequence at s[i]; returns its length, or 0 if it is malformed (overlong,
// surrogate, beyond U+10FFFF, truncated).
std::size_t utf8_decode(std::string_view s, std::size_t i, char32_t& cp) {
  const auto b0 = static_cast<unsigned char>(s[i]);
  if (b0 < 0x80) {
    cp = b0;
    return 1;
  }
  std::size_t len = 0;
  char32_t min = 0;
  if ((b0 & 0xE0) == 0xC0) len = 2, cp = b0 & 0x1Fu, min = 0x80;
  else if ((b0 & 0xF0) == 0xE0) len = 3, cp = b0 & 0x0Fu, min = 0x800;
  else if ((b0 & 0xF8) == 0xF0) len = 4, cp = b0 & 0x07u, min = 0x10000;
  else return 0;
  if (s.size() - i < len) return 0;
  for (std::size_t k = 1; k < len; ++k) {
    const auto b = static_cast<unsigned char>(s[i + k]);
    if ((b & 0xC0) != 0x80) return 0;
    cp = (cp << 6) | (b & 0x3Fu);
  }
  if (cp < min || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return 0;
  return len;
}

// Code points no configuration needs and some parsers mishandle.
const char* odd_code_point(char32_t cp, std::size_t offset) {
  if (cp == '\t' || cp == '\n' || cp == '\r') return nullptr;
  if (cp < 0x20 || cp == 0x7F) return "control character";
  if (cp >= 0x80 && cp <= 0x9F) return "C1 control character";
  if (cp == 0xFEFF && offset != 0) return "byte-order mark inside the text";
  if ((cp >= 0xFDD0 && cp <= 0xFDEF) || (cp & 0xFFFE) == 0xFFFE) return "Unicode noncharacter";
  return nullptr;
}

class Scanner {
 public:
  Scanner(std::string_view text, const std::string& name) : s_(text), name_(name) {}

  Status run() {
    if (s_.size() >= 3 && s_.substr(0, 3) == "\xEF\xBB\xBF") i_ = 3;
    line_start();
    while (i_ < s_.size()) {
      char32_t cp = 0;
      const std::size_t len = utf8_decode(s_, i_, cp);
      if (len == 0) return fail("malformed UTF-8");
      if (const char* odd = odd_code_point(cp, i_))
        return fail(std::string(odd) + " U+" + hex(cp) + " is not allowed");
      if (cp >= 0x80 && !in_string_ && !in_comment_)
        return fail("non-ASCII character U+" + hex(cp) + " outside a string or comment");
      if (Status st = step(cp); !st) return st;
      i_ += len;
      if (cp == '\n') ++line_, col_ = 1, line_start();
      else ++col_;
    }
    return {};
  }

 private:
  // One code point of the lexical state machine: strings, comments, keys and brackets.
  Status step(char32_t c) {
    if (in_comment_) {
      if (c == '\n') in_comment_ = false;
      return {};
    }
    if (in_string_) {
      if (escape_) {
        escape_ = false;
      } else if (c == '\\' && quote_ == '"') {
        escape_ = true;
      } else if (c == static_cast<char32_t>(quote_)) {
        if (!multiline_) {
          in_string_ = false;
        } else if (s_.substr(i_, 3) == std::string(3, quote_)) {
          // Closing delimiter; up to two more quotes may belong to the content.
          std::size_t k = i_ + 3;
          while (k < s_.size() && k < i_ + 5 && s_[k] == quote_) ++k;
          col_ += static_cast<int>(k - i_ - 1);
          i_ = k - 1;
          in_string_ = false;
        }
      } else if (c == '\n' && !multiline_) {
        in_string_ = false;  // unterminated; toml++ reports it
      }
      return {};
    }
    switch (c) {
      case '#':
        in_comment_ = true;
        break;
      case '"':
      case '\'':
        quote_ = static_cast<char>(c);
        multiline_ = s_.substr(i_, 3) == std::string(3, quote_);
        if (multiline_) i_ += 2, col_ += 2;
        in_string_ = true;
        break;
      case '.':
        if (in_key_ && ++parts_ > kMaxTomlKeyParts)
          return fail("dotted key has more than " + std::to_string(kMaxTomlKeyParts) + " parts");
        break;
      case '=':
        if (in_key_) in_key_ = false;
        break;
      case '[':
        if (in_key_ && !header_ && depth_.empty()) {
          header_ = true;  // [table] or [[array of tables]]
          parts_ = 1;
        } else if (!header_) {
          if (Status st = push('['); !st) return st;
        }
        break;
      case ']':
        if (header_) {
          header_ = false, in_key_ = false;
        } else if (!depth_.empty() && depth_.back() == '[') {
          depth_.pop_back();
        }
        break;
      case '{':
        if (Status st = push('{'); !st) return st;
        in_key_ = true, parts_ = 1;
        break;
      case '}':
        if (!depth_.empty() && depth_.back() == '{') depth_.pop_back();
        in_key_ = false;
        break;
      case ',':
        if (!depth_.empty() && depth_.back() == '{') in_key_ = true, parts_ = 1;
        break;
      default:
        break;
    }
    return {};
  }

  Status push(char b) {
    if (static_cast<int>(depth_.size()) >= kMaxTomlNesting)
      return fail("arrays and inline tables nested more than " + std::to_string(kMaxTomlNesting) + " deep");
    depth_.push_back(b);
    return {};
  }
  // A new line starts a key unless it continues a multi-line array or string.
  void line_start() {
    if (!in_string_ && depth_.empty()) in_key_ = true, header_ = false, parts_ = 1;
  }
  Status fail(const std::string& what) const {
    return Error{name_ + ":" + std::to_string(line_) + ":" + std::to_string(col_) + ": " + what};
  }
  static std::string hex(char32_t cp) {
    char buf[16];
    std::snprintf(buf, sizeof buf, "%04X", static_cast<unsigned>(cp));
    return buf;
  }

  std::string_view s_;
  const std::string& name_;
  std::size_t i_ = 0;
  int line_ = 1, col_ = 1;
  bool in_comment_ = false, in_string_ = false, multiline_ = false, escape_ = false;
  char quote_ = '"';
  bool in_key_ = true, header_ = false;
  int parts_ = 1;
  std::vector<char> depth_;
};

}  // namespace

Status check_toml_text(std::string_view text, const std::string& name, std::uint64_t max_bytes) {
  if (text.size() > max_bytes)
    return Error{name + ": " + std::to_string(text.size()) + " bytes, more than the " + std::to_string(max_bytes) +
                 "-byte limit"};
  return Scanner(text, name).run();
}

Result<toml::table> parse_toml(std::string_view text, const std::string& name, std::uint64_t max_bytes) {
  if (Status st = check_toml_text(text, name, max_bytes); !st) return Error{st.error()};
  try {
    return toml::parse(text, std::string_view(name));
  } catch (const toml::parse_error& e) {
    const auto& b = e.source().begin;
    return Error{name + ":" + std::to_string(b.line) + ":" + std::to_string(b.column) + ": " +
                 std::string(e.description())};
  } catch (const std::exception& e) {
    return Error{name + ": " + e.what()};
  }
}

Result<toml::table> load_toml(const std::string& path, std::uint64_t max_bytes, const char* what) {
  auto text = read_regular_file(path, max_bytes, what);
  if (!text) return Error{text.error()};
  return parse_toml(*text, path, max_bytes);
}

}  // namespace posegraph
