#include "host/report_table.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <optional>
#include <sstream>
#include <utility>

#include "host/report.h"

namespace trajbench::host {
namespace {

// The shape of a number as `{:.Ng}`, `{:.2e}` or `{:.4f}` print it, for
// siunitx's table-format: sign, integer digits, decimals, and an exponent's
// sign and digits. Empty when `text` is not such a number.
struct NumberShape {
  bool sign = false;
  int integer = 0, decimals = 0;
  bool exponent_sign = false;
  int exponent = 0;
};
std::optional<NumberShape> ShapeOf(const std::string& text) {
  NumberShape n;
  size_t i = 0;
  auto digits = [&](int* count) {
    const size_t start = i;
    while (i < text.size() && std::isdigit(static_cast<unsigned char>(text[i])))
      ++i;
    *count = static_cast<int>(i - start);
    return *count > 0;
  };
  if (i < text.size() && text[i] == '-') n.sign = true, ++i;
  if (!digits(&n.integer)) return std::nullopt;
  if (i < text.size() && text[i] == '.') {
    ++i;
    if (!digits(&n.decimals)) return std::nullopt;
  }
  if (i < text.size() && text[i] == 'e') {
    ++i;
    if (i < text.size() && (text[i] == '-' || text[i] == '+')) {
      n.exponent_sign = text[i] == '-';
      ++i;
    }
    if (!digits(&n.exponent)) return std::nullopt;
  }
  if (i != text.size()) return std::nullopt;
  return n;
}

// The cells that stand for no number in a numeric column.
bool NoNumber(const std::string& cell) {
  return cell == "-" || cell == "inf" || cell == "-inf" || cell == "nan" ||
         cell.empty();
}

// Text cells longer than this wrap (ColumnSpec).
constexpr size_t kWrapText = 12;

// A column's siunitx S specification, aligning its numbers on the decimal
// point (and on the exponent), or "l" when some cell is text.
std::string ColumnSpec(const Table& t, size_t c) {
  NumberShape all;
  bool any = false;
  for (const auto& row : t.rows) {
    if (c >= row.size() || NoNumber(row[c])) continue;
    const std::optional<NumberShape> n = ShapeOf(row[c]);
    if (!n) {
      any = false;
      break;
    }
    any = true;
    all.sign |= n->sign;
    all.integer = std::max(all.integer, n->integer);
    all.decimals = std::max(all.decimals, n->decimals);
    all.exponent_sign |= n->exponent_sign;
    all.exponent = std::max(all.exponent, n->exponent);
  }
  if (!any) {
    // Long text (a verdict with its failing parts) wraps in a column of
    // its own width, ragged right (array's >{...}).
    size_t widest = 0;
    for (const auto& row : t.rows) {
      if (c < row.size()) widest = std::max(widest, row[c].size());
    }
    return widest > kWrapText ? ">{\\raggedright\\arraybackslash}p{6em}" : "l";
  }
  std::string format = all.sign ? "-" : "";
  format += std::to_string(all.integer);
  if (all.decimals) format += "." + std::to_string(all.decimals);
  if (all.exponent) {
    format += all.exponent_sign ? "e-" : "e";
    format += std::to_string(all.exponent);
  }
  return "S[table-format=" + format + "]";
}

// A cell of a LaTeX table: a number as it is (siunitx typesets it, with a
// math minus), text braced in numeric columns, "-" as an en dash, infinity
// as the symbol.
std::string LatexCell(const std::string& cell, bool numeric) {
  if (numeric && ShapeOf(cell)) return cell;
  std::string text;
  if (cell == "-") {
    text = "--";
  } else if (cell == "inf" || cell == "-inf") {
    text = cell == "inf" ? "$\\infty$" : "$-\\infty$";
  } else {
    // A list (failing parts) may break after its commas.
    std::string spaced;
    for (size_t i = 0; i < cell.size(); ++i) {
      spaced += cell[i];
      if (cell[i] == ',' && i + 1 < cell.size() && cell[i + 1] != ' ')
        spaced += ' ';
    }
    text = LatexEscape(spaced);
  }
  return numeric ? "{" + text + "}" : text;
}

// A header cell: text longer than a few characters stacked word by word
// on lines (a nested tabular), so that a header is no wider than its column
// needs.
std::string LatexHeader(const std::string& header) {
  constexpr size_t kLine = 6;
  // Field names (dense_defect_max) read as words.
  std::string spaced = header == "iterations" ? "iter." : header;
  std::replace(spaced.begin(), spaced.end(), '_', ' ');
  if (spaced.size() <= kLine || spaced.find(' ') == std::string::npos) {
    return LatexEscape(spaced);
  }
  std::vector<std::string> lines;
  std::stringstream words(spaced);
  std::string word;
  while (words >> word) {
    if (!lines.empty() && lines.back().size() + 1 + word.size() <= kLine) {
      lines.back() += " " + word;
    } else {
      lines.push_back(word);
    }
  }
  std::string s = "\\begin{tabular}[b]{@{}c@{}}";
  for (size_t i = 0; i < lines.size(); ++i) {
    // "{}" keeps a following '[' from reading as \\'s optional argument.
    if (i) s += "\\\\{}";
    s += LatexEscape(lines[i]);
  }
  return s + "\\end{tabular}";
}

}  // namespace

std::string Markdown(const Table& t) {
  std::string s = "### " + t.title + "\n\n|";
  for (const auto& h : t.header) s += " " + h + " |";
  s += "\n|";
  for (size_t i = 0; i < t.header.size(); ++i) s += "---|";
  s += "\n";
  for (const auto& r : t.rows) {
    s += "|";
    for (const auto& c : r) {
      // Appended piece by piece: GCC 12 warns (-Wrestrict, a false
      // positive) on " " + std::string here.
      s += ' ';
      s += MarkdownCell(c);
      s += " |";
    }
    s += "\n";
  }
  return s + "\n";
}

// Every character TeX treats specially, and line breaks (which would end
// a table row), so that no label can inject code into a report.
std::string LatexEscape(const std::string& in) {
  std::string s;
  for (char c : in) {
    switch (c) {
      case '_':
      case '%':
      case '&':
      case '#':
      case '$':
      case '{':
      case '}':
        s += '\\';
        s += c;
        break;
      case '\\':
        s += "\\textbackslash{}";
        break;
      case '~':
        s += "\\textasciitilde{}";
        break;
      case '^':
        s += "\\textasciicircum{}";
        break;
      // Text-mode glyphs: in the default OT1 encoding the characters
      // themselves print as other ones.
      case '<':
        s += "\\textless{}";
        break;
      case '>':
        s += "\\textgreater{}";
        break;
      case '|':
        s += "\\textbar{}";
        break;
      case '\n':
      case '\r':
        s += ' ';
        break;
      default:
        s += c;
    }
  }
  return s;
}

// A booktabs table in a float with caption and label, numbers aligned on
// the decimal point by siunitx (the preamble needs \usepackage{array, booktabs,
// siunitx} and, for rotated headers, graphicx: Report's header says so).
std::string Latex(const Table& in) {
  // The group column leaves the columns; its rows are kept together, in
  // the order of their groups' first rows.
  Table t = in;
  std::vector<std::string> groups;
  if (t.group_column >= 0) {
    const size_t g = static_cast<size_t>(t.group_column);
    std::vector<std::pair<std::string, std::vector<std::string>>> rows;
    for (auto& r : t.rows) {
      std::string key = r[g];
      r.erase(r.begin() + g);
      rows.emplace_back(std::move(key), std::move(r));
    }
    std::vector<std::string> order;
    for (const auto& [key, row] : rows) {
      if (std::find(order.begin(), order.end(), key) == order.end())
        order.push_back(key);
    }
    std::stable_sort(rows.begin(), rows.end(),
                     [&](const auto& a, const auto& b) {
                       return std::find(order.begin(), order.end(), a.first) <
                              std::find(order.begin(), order.end(), b.first);
                     });
    t.rows.clear();
    for (auto& [key, row] : rows) {
      groups.push_back(key);
      t.rows.push_back(std::move(row));
    }
    t.header.erase(t.header.begin() + g);
  }
  std::vector<std::string> specs;
  for (size_t c = 0; c < t.header.size(); ++c)
    specs.push_back(ColumnSpec(t, c));
  std::string s =
      "\\begin{table}[htbp]\n\\centering\n\\footnotesize\n"
      "\\setlength{\\tabcolsep}{3pt}\n";
  s += "\\caption{" + LatexEscape(t.title) + "}\n";
  if (!t.label.empty()) s += "\\label{tab:" + t.label + "}\n";
  s += "\\begin{tabular}{@{}";
  for (const std::string& spec : specs) s += spec;
  s += "@{}}\n\\toprule\n";
  for (size_t i = 0; i < t.header.size(); ++i) {
    if (i) s += " & ";
    std::string h = t.rotate_header && i > 0
                        ? "\\rotatebox{90}{" + LatexEscape(t.header[i]) + "}"
                        : LatexHeader(t.header[i]);
    // A header over an S column is text: braced.
    s += specs[i][0] == 'S' ? "{" + h + "}" : h;
  }
  s += " \\\\\n";
  for (size_t k = 0; k < t.rows.size(); ++k) {
    if (groups.empty() ? k == 0 : k == 0 || groups[k] != groups[k - 1]) {
      s += "\\midrule\n";
      if (!groups.empty()) {
        s += fmt::format(
            "\\multicolumn{{{}}}{{@{{}}l}}{{\\textit{{{}}}}} \\\\\n",
            t.header.size(), LatexEscape(groups[k]));
      }
    }
    const auto& r = t.rows[k];
    for (size_t i = 0; i < r.size(); ++i) {
      if (i) s += " & ";
      s += LatexCell(r[i], specs[i][0] == 'S');
    }
    s += " \\\\\n";
  }
  if (t.rows.empty()) s += "\\midrule\n";
  return s + "\\bottomrule\n\\end{tabular}\n\\end{table}\n\n";
}

}  // namespace trajbench::host
