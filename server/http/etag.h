#pragma once
/// @file etag.h
/// Entity tags of response bodies and If-None-Match (RFC 9110 8.8.3, 13.1.2).

#include <string>
#include <string_view>

namespace nonholo {

/// Strong entity tag of a body: FNV-1a 64 in hex, quoted.
std::string EntityTag(std::string_view body);

/// Whether an If-None-Match header value matches `etag` (weak comparison, RFC 9110 13.1.2).
bool NoneMatch(const std::string& header, const std::string& etag);

}  // namespace nonholo
