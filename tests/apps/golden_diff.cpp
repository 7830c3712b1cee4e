// Compares a tool's output with its golden file: the same lines and tokens, numbers equal to
// a relative 1e-9 (absolute 1e-12), so that the last printed digit of a double may differ
// across compilers while a changed result never passes. Exit 0 when equal; else prints the
// first difference and exits 1.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

namespace {

std::vector<std::string> lines_of(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    std::cerr << "golden_diff: cannot open " << path << "\n";
    std::exit(2);
  }
  std::vector<std::string> v;
  std::string l;
  while (std::getline(in, l)) v.push_back(l);
  return v;
}

std::vector<std::string> tokens(const std::string& line) {
  std::vector<std::string> t;
  std::string cur;
  for (char c : line) {
    if (c == ' ' || c == ',' || c == ':' || c == '[' || c == ']' || c == '{' || c == '}' || c == '"' ||
        c == '\t' || c == '@' || c == ';' || c == '(' || c == ')') {
      if (!cur.empty()) t.push_back(cur);
      cur.clear();
      if (c != ' ' && c != '\t') t.emplace_back(1, c);
    } else {
      cur += c;
    }
  }
  if (!cur.empty()) t.push_back(cur);
  return t;
}

bool number(const std::string& s, double* v) {
  char* end = nullptr;
  *v = std::strtod(s.c_str(), &end);
  return end && *end == '\0' && !s.empty();
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: golden_diff EXPECTED ACTUAL\n";
    return 2;
  }
  const auto a = lines_of(argv[1]);
  const auto b = lines_of(argv[2]);
  for (std::size_t i = 0; i < std::max(a.size(), b.size()); ++i) {
    const std::string la = i < a.size() ? a[i] : "<end of file>";
    const std::string lb = i < b.size() ? b[i] : "<end of file>";
    const auto ta = tokens(la);
    const auto tb = tokens(lb);
    bool same = ta.size() == tb.size();
    for (std::size_t k = 0; same && k < ta.size(); ++k) {
      double x = 0, y = 0;
      if (number(ta[k], &x) && number(tb[k], &y)) {
        same = std::abs(x - y) <= std::max(1e-9 * std::max(std::abs(x), std::abs(y)), 1e-12) ||
               (std::isinf(x) && x == y);
      } else {
        same = ta[k] == tb[k];
      }
    }
    if (!same) {
      std::cerr << "line " << i + 1 << " differs:\n  expected: " << la << "\n  actual:   " << lb << "\n";
      return 1;
    }
  }
  return 0;
}
