// SVG text is always well-formed XML: escaped markup, no control characters, whole UTF-8.
#include "loopsmith/io/svg.hpp"

#include <catch2/catch.hpp>
#include <string>
#include <vector>

using namespace loopsmith;

namespace {
// Whether s is valid UTF-8 (RFC 3629: no overlong forms, no surrogates, at most U+10FFFF).
bool valid_utf8(const std::string& s) {
  for (std::size_t i = 0; i < s.size();) {
    const auto c = static_cast<unsigned char>(s[i]);
    std::size_t n = c < 0x80 ? 1 : (c >> 5) == 0x6 ? 2 : (c >> 4) == 0xE ? 3 : (c >> 3) == 0x1E ? 4 : 0;
    if (n == 0 || i + n > s.size()) return false;
    unsigned cp = n == 1 ? c : c & (0x7Fu >> n);
    for (std::size_t k = 1; k < n; ++k) {
      const auto d = static_cast<unsigned char>(s[i + k]);
      if ((d & 0xC0) != 0x80) return false;
      cp = (cp << 6) | (d & 0x3F);
    }
    if ((n == 2 && cp < 0x80) || (n == 3 && cp < 0x800) || (n == 4 && cp < 0x10000) || cp > 0x10FFFF ||
        (cp >= 0xD800 && cp <= 0xDFFF))
      return false;
    i += n;
  }
  return true;
}

bool has_xml_forbidden_control(const std::string& s) {
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    if ((c < 0x20 && c != '\t' && c != '\n' && c != '\r') || c == 0x7f) return true;
  }
  return false;
}
}  // namespace

TEST_CASE("svg: markup is escaped and control characters become U+FFFD") {
  CHECK(io::xml_escape("a<b & \"c\">") == "a&lt;b &amp; &quot;c&quot;&gt;");
  CHECK(io::xml_escape(std::string("a\x01" "b\x1b[31m", 8)) == "a\xEF\xBF\xBD" "b\xEF\xBF\xBD[31m");
  CHECK(io::xml_escape("tab\tok") == "tab\tok");
}

TEST_CASE("svg: a long legend name is cut between characters, never inside one") {
  // 20 ASCII bytes then "é" (2 bytes): the 21-byte cut falls inside it.
  const std::string name = std::string(20, 'p') + "\xC3\xA9" + "posture two";
  io::SvgPlot plot({0.0, 1.0, false, "w", {}}, {0.0, 1.0, false, "dB", {}}, "t\x07itle");
  const std::vector<double> x{0.0, 1.0}, y{0.0, 1.0};
  io::LineStyle style;
  plot.series(x, y, style, name);
  plot.side_note(std::string("note \x00 end", 10));
  const std::string svg = plot.str();
  CHECK(valid_utf8(svg));
  CHECK_FALSE(has_xml_forbidden_control(svg));
  CHECK(svg.find(std::string(20, 'p') + "…") != std::string::npos);
}
