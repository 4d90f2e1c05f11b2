// host/utf8.hpp -- UTF-8 validation of the text files cakeflow reads (case, meta and CSV files).
//
// TOML files are UTF-8 by definition, and toml11 3.7.1 (Debian 12) reads past the end of its buffer
// on a literal string ('...') holding an invalid UTF-8 sequence (found by tests/fuzz/fuzz_case):
// every text goes through this check before toml11 sees it, and a file that is not UTF-8 is refused
// with its line, column and byte instead.
#pragma once

#include <cstddef>
#include <cstdio>
#include <string>

namespace cakeflow {

// Offset of the first byte of `s` that does not start a well-formed UTF-8 sequence (RFC 3629: no
// overlong forms, no surrogates, nothing above U+10FFFF), or std::string::npos when `s` is UTF-8.
inline std::size_t invalid_utf8_at(const std::string& s)
{
  const std::size_t n = s.size();
  for (std::size_t i = 0; i < n;) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    std::size_t len = 0;
    unsigned char lo = 0x80, hi = 0xBF;  // allowed range of the second byte
    if (c < 0x80) len = 1;
    else if (c >= 0xC2 && c <= 0xDF) len = 2;
    else if (c == 0xE0) len = 3, lo = 0xA0;
    else if ((c >= 0xE1 && c <= 0xEC) || c == 0xEE || c == 0xEF) len = 3;
    else if (c == 0xED) len = 3, hi = 0x9F;
    else if (c == 0xF0) len = 4, lo = 0x90;
    else if (c >= 0xF1 && c <= 0xF3) len = 4;
    else if (c == 0xF4) len = 4, hi = 0x8F;
    else return i;
    if (i + len > n) return i;
    for (std::size_t k = 1; k < len; ++k) {
      const unsigned char b = static_cast<unsigned char>(s[i + k]);
      if (k == 1 ? (b < lo || b > hi) : (b < 0x80 || b > 0xBF)) return i;
    }
    i += len;
  }
  return std::string::npos;
}

// "line L, column C: byte 0xXX is not valid UTF-8" for the offset `at` of `s`.
inline std::string utf8_error_where(const std::string& s, std::size_t at)
{
  std::size_t line = 1, col = 1;
  for (std::size_t i = 0; i < at; ++i) {
    if (s[i] == '\n') {
      ++line;
      col = 1;
    } else {
      ++col;
    }
  }
  char b[96];
  std::snprintf(b, sizeof b, "line %zu, column %zu: byte 0x%02x is not valid UTF-8", line, col,
                static_cast<unsigned>(static_cast<unsigned char>(s[at])));
  return b;
}

}  // namespace cakeflow
