#include "server/http/cursor.h"

#include "server/http/query.h"

namespace nonholo {

std::string EncodeOpaque(std::string_view raw) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_";
  std::string out;
  std::uint32_t buffer = 0;
  int bits = 0;
  for (unsigned char c : raw) {
    buffer = (buffer << 8) | c;
    bits += 8;
    while (bits >= 6) {
      bits -= 6;
      out += kAlphabet[(buffer >> bits) & 63];
    }
  }
  if (bits > 0) out += kAlphabet[(buffer << (6 - bits)) & 63];
  return out;
}

std::optional<std::string> DecodeOpaque(std::string_view cursor) {
  std::string raw;
  std::uint32_t buffer = 0;
  int bits = 0;
  for (char c : cursor) {
    int v = -1;
    if (c >= 'A' && c <= 'Z') v = c - 'A';
    if (c >= 'a' && c <= 'z') v = c - 'a' + 26;
    if (c >= '0' && c <= '9') v = c - '0' + 52;
    if (c == '-') v = 62;
    if (c == '_') v = 63;
    if (v < 0) return std::nullopt;
    buffer = (buffer << 6) | static_cast<std::uint32_t>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      raw += static_cast<char>((buffer >> bits) & 0xff);
    }
  }
  return raw;
}

std::string EncodeCursor(std::int64_t id) { return EncodeOpaque("v1:" + std::to_string(id)); }

std::optional<std::int64_t> DecodeCursor(std::string_view cursor) {
  const std::optional<std::string> raw = DecodeOpaque(cursor);
  if (!raw || !raw->starts_with("v1:")) return std::nullopt;
  const std::optional<std::int64_t> id = ParseInteger(std::string_view(*raw).substr(3));
  if (!id || *id < 1) return std::nullopt;
  return id;
}

}  // namespace nonholo
