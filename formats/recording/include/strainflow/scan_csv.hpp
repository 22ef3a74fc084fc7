// SPDX-License-Identifier: Apache-2.0
// What every reader of a Scan CSV (docs/model.md section 6) must do alike:
// the replay driver and `strainflow convert` both use these.
#pragma once

#include <charconv>
#include <cstdint>
#include <string>

namespace sf::scan_csv {

// A UTF-8 byte-order mark (spreadsheets write one) is no part of the first
// column's name.
inline void strip_bom(std::string& header) {
  if (header.rfind("\xEF\xBB\xBF", 0) == 0) header.erase(0, 3);
}

// A seq cell starting at p (the line ends at `end`): a whole number >= 0,
// followed by ',' or the line's end. Not a double: an empty or nan cell
// would become 2^63, a negative one wrap, one above 2^53 lose digits.
// Returns the position after the number, or nullptr if the cell is not one.
inline const char* parse_seq(const char* p, const char* end, uint64_t& out) {
  const auto r = std::from_chars(p, end, out);
  if (r.ec != std::errc() || (r.ptr != end && *r.ptr != ',')) return nullptr;
  return r.ptr;
}

}  // namespace sf::scan_csv
