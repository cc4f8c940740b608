#pragma once
/// @file cursor.h
/// Opaque pagination cursors: "v1:<id>" (or another text) in unpadded base64url. A cursor names
/// the last item of a page; the next page starts after it.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace nonholo {

/// `raw` in unpadded base64url.
std::string EncodeOpaque(std::string_view raw);

/// The text of an EncodeOpaque cursor; empty for anything that is not base64url.
std::optional<std::string> DecodeOpaque(std::string_view cursor);

/// The cursor of the item with id `id`.
std::string EncodeCursor(std::int64_t id);

/// The id a cursor this server issued names (>= 1); empty for anything else.
std::optional<std::int64_t> DecodeCursor(std::string_view cursor);

}  // namespace nonholo
